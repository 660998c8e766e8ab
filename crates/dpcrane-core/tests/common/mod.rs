//! What several core test files share: the README's two-box scenario.
#![allow(dead_code)]

use dpcrane_core::scenario::Obstacle;
use dpcrane_core::Scenario;

/// The README's two boxes (payload half height 0.1 m, clearance 0.05 m), no paper wall,
/// the paper's crane, limits and method.
pub fn two_boxes() -> Scenario {
    let mut s = Scenario::paper();
    s.task.target = 2.0;
    (s.task.obstacle_position, s.task.obstacle_top) = (None, None);
    s.task.payload_half_height = 0.1;
    s.task.clearance = 0.05;
    s.obstacles = vec![
        Obstacle {
            left: 0.4,
            right: 0.6,
            top: 1.5,
        },
        Obstacle {
            left: 1.3,
            right: 1.6,
            top: 1.3,
        },
    ];
    s
}

/// Asserts that `docs/<page>` states `text` (whitespace runs compared as one space, so
/// the page may wrap it): a number the docs quote from a test fails that test when a
/// change moves it, instead of leaving the page wrong. The page is found in the first
/// ancestor of the test's package that has `docs/<page>`, so the workspace-root tests can
/// include this file too (`#[path]`).
pub fn assert_doc_says(page: &str, text: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|dir| dir.join("docs").join(page))
        .find(|path| path.is_file())
        .unwrap_or_else(|| panic!("no docs/{page} above {}", env!("CARGO_MANIFEST_DIR")));
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let (doc, text) = (squash(&doc), squash(text));
    assert!(doc.contains(&text), "docs/{page} does not say: {text}");
}
