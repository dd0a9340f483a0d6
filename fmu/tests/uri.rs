//! `file:` URIs as masters pass them in fmuResourceLocation.
use std::path::PathBuf;

use FunnelMRAC::uri::file_uri_to_path;

#[test]
fn accepts_the_usual_forms() {
    let expected = Some(PathBuf::from("/tmp/fmu/resources/"));
    assert_eq!(file_uri_to_path("file:///tmp/fmu/resources/"), expected);
    assert_eq!(file_uri_to_path("file://localhost/tmp/fmu/resources/"), expected);
    assert_eq!(file_uri_to_path("file:/tmp/fmu/resources/"), expected);
}

#[test]
fn decodes_percent_escapes() {
    assert_eq!(
        file_uri_to_path("file:///tmp/my%20fmu/r%C3%A4/"),
        Some(PathBuf::from("/tmp/my fmu/rä/"))
    );
}

#[test]
fn rejects_non_local_and_malformed_uris() {
    assert_eq!(file_uri_to_path("http://example.com/x"), None);
    assert_eq!(file_uri_to_path("file://server/share"), None);
    assert_eq!(file_uri_to_path("file:///tmp/bad%zz"), None);
    assert_eq!(file_uri_to_path("file:///tmp/truncated%2"), None);
    assert_eq!(file_uri_to_path("file:relative/path"), None);
}
