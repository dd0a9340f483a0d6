//! The modules of the core (`src/`) and of the FMU glue (`fmu/src/`) each form an acyclic graph: no module
//! reaches itself through `crate::` paths.
//!
//! Read from the sources (every `crate::<module>` mention, in `use` lines or inline paths, counts), so the
//! check also covers modules added later. A crate root only declares and re-exports and is left out.
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module → the sibling modules its file mentions as `crate::<name>`.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph = BTreeMap::new();
    for entry in std::fs::read_dir(src).unwrap_or_else(|e| panic!("{}: {e}", src.display())) {
        let path = entry.expect("directory entry").path();
        let name = match path.file_stem().and_then(|s| s.to_str()) {
            Some(name) if path.extension().is_some_and(|e| e == "rs") && name != "lib" => name.to_string(),
            _ => continue,
        };
        let text = std::fs::read_to_string(&path).expect("source is readable");
        let mut deps = BTreeSet::new();
        for (at, _) in text.match_indices("crate::") {
            let tail = &text[at + "crate::".len()..];
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(tail.len());
            let dep = &tail[..end];
            if !dep.is_empty() && dep != name {
                deps.insert(dep.to_string());
            }
        }
        // `crate::{a, b}` groups would hide names from the scan above: refuse them rather than miss an edge.
        assert!(
            !text.contains("crate::{"),
            "{}: write one `use crate::module::…` per module so the cycle check can read it",
            path.display()
        );
        graph.insert(name, deps);
    }
    graph
}

/// A cycle as a path of module names, if there is one (depth-first search with an explicit stack).
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(start) = path.iter().position(|n| n == node) {
            let mut cycle = path[start..].to_vec();
            cycle.push(node.to_string());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for dep in graph.get(node).into_iter().flatten() {
            if let Some(cycle) = visit(dep, graph, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|node| visit(node, graph, &mut Vec::new(), &mut done))
}

#[test]
fn core_modules_import_no_module_that_imports_them_back() {
    let graph = graph(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert!(graph.contains_key("controller") && graph.contains_key("funnel"));
    assert!(
        graph["controller"].contains("funnel"),
        "the scan must see controller → funnel"
    );
    if let Some(cycle) = find_cycle(&graph) {
        panic!("import cycle in src/: {}", cycle.join(" → "));
    }
}

fn fmu_graph() -> BTreeMap<String, BTreeSet<String>> {
    graph(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/src"))
}

#[test]
fn fmu_modules_import_no_module_that_imports_them_back() {
    let graph = fmu_graph();
    assert!(
        graph.get("model").is_some_and(|deps| deps.contains("machine")),
        "the scan must see model → machine"
    );
    if let Some(cycle) = find_cycle(&graph) {
        panic!("import cycle in fmu/src/: {}", cycle.join(" → "));
    }
}

#[test]
fn the_cycle_check_finds_a_back_edge_in_the_fmu_graph() {
    // The cycles issue 24 removed, put back one at a time: each must be found, through the module it adds.
    for (from, to) in [("vocabulary", "table"), ("global", "flat"), ("model", "access")] {
        let mut graph = fmu_graph();
        graph
            .get_mut(from)
            .expect("a module of fmu/src")
            .insert(to.to_string());
        let cycle = find_cycle(&graph).unwrap_or_else(|| panic!("{from} → {to} closes a cycle"));
        assert!(
            cycle.contains(&from.to_string()) && cycle.contains(&to.to_string()),
            "{cycle:?}"
        );
    }
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("a", &["b"][..]),
        ("b", &["c"][..]),
        ("c", &["a"][..]),
        ("d", &[][..]),
    ]
    .into_iter()
    .map(|(n, d)| (n.to_string(), d.iter().map(|s| s.to_string()).collect()))
    .collect();
    let cycle = find_cycle(&graph).expect("a → b → c → a is a cycle");
    assert_eq!(cycle.first(), cycle.last());
    assert_eq!(cycle.len(), 4);
}
