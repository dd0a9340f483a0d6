//! The archive layout the packager writes (FMI 2.0.5 §2.3).
use std::io::Read as _;

use fmu_tools::model_description;
use fmu_tools::package::{fmu_entries, write_zip};
use FunnelMRAC::vars;

#[test]
fn the_archive_has_the_fmi_layout_deflated_with_forward_slashes() {
    let dir = std::env::temp_dir().join(format!("funnel-mrac-package-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("FunnelMRAC.fmu");
    write_zip(&path, &fmu_entries(b"\x7fELF stand-in".to_vec())).unwrap();

    let mut archive = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let mut names = Vec::new();
    for i in 0..archive.len() {
        let entry = archive.by_index(i).unwrap();
        assert_eq!(
            entry.compression(),
            zip::CompressionMethod::Deflated,
            "{}",
            entry.name()
        );
        assert!(!entry.name().contains('\\') && !entry.name().starts_with('/'));
        names.push(entry.name().to_string());
    }
    names.sort();
    assert_eq!(
        names,
        [
            "binaries/linux64/FunnelMRAC.so",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/airframe.json",
            "resources/gains/baseline.json",
            "resources/gains/classical.json",
            "resources/gains/funnel.json",
            "resources/missions/lemniscate.json",
        ]
    );
    let mut xml = String::new();
    archive
        .by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    assert_eq!(xml, model_description::generate());
    assert!(xml.contains(vars::guid()));
    // The airframe file is the one built in, and every shipped gains file is accepted by the core for the kind it
    // is named after.
    let mut text = String::new();
    archive
        .by_name("resources/airframe.json")
        .unwrap()
        .read_to_string(&mut text)
        .unwrap();
    assert_eq!(
        funnel_mrac::Airframe::from_json_str(&text),
        FunnelMRAC::airframe::embedded()
    );
    for kind in ["funnel", "classical", "baseline"] {
        let mut text = String::new();
        archive
            .by_name(&format!("resources/gains/{kind}.json"))
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        let gains = funnel_mrac::Gains::from_json_str(&text).unwrap();
        assert_eq!(gains.controller.name(), kind);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
