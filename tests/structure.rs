//! The module graphs of the three crates (`dpcrane-core`, the Python bindings and the
//! CLI) have no cycles: shared vocabulary sits below the modules that use it.
//!
//! A module's dependencies are the top-level modules its non-test code names through
//! `crate::` (also inside grouped imports, `use crate::{a, b::{c, d}}`, over several
//! lines) or through `super::` paths that climb to the crate root. Comments, string and
//! character literals and every `#[cfg(test)]` item are skipped; a submodule counts as
//! its top-level module, and the crate root (`lib.rs`, `main.rs`) is not a module that
//! others import (it declares them all).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The three crates' source directories, from the workspace root.
const CRATES: [&str; 3] = [
    "crates/dpcrane-core/src",
    "crates/dpcrane-py/src",
    "crates/dpcrane-cli/src",
];

/// The module path of a source file: `lib.rs`/`main.rs` → [], `a.rs` and `a/mod.rs` →
/// [a], `a/b.rs` → [a, b].
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| {
            c.as_os_str()
                .to_string_lossy()
                .trim_end_matches(".rs")
                .to_string()
        })
        .collect();
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    if parts.len() == 1 && (parts[0] == "lib" || parts[0] == "main") {
        parts.clear();
    }
    parts
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// At `c[i]`, the start of a raw string literal (`r"`, `r#"`, `br##"`, …): the length of
/// its prefix (`r` or `br`) and its number of `#`.
fn raw_string_at(c: &[char], i: usize) -> Option<(usize, usize)> {
    let prefix = match (c.get(i), c.get(i + 1)) {
        (Some('r'), _) => 1,
        (Some('b'), Some('r')) => 2,
        _ => return None,
    };
    let hashes = c[i + prefix..].iter().take_while(|&&h| h == '#').count();
    (c.get(i + prefix + hashes) == Some(&'"')).then_some((prefix, hashes))
}

/// The code of a file without comments and with every string and character literal
/// emptied (`""`, `' '`), so that neither a `crate::` in text nor a brace in a literal
/// is read as code. Lifetimes stay (`'a` is not a literal).
fn strip_comments_and_literals(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let prev_ident = i > 0 && is_ident(c[i - 1]);
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            // Block comments nest.
            let mut depth = 0;
            loop {
                if i >= c.len() {
                    break;
                }
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if let Some((prefix, hashes)) = raw_string_at(&c, i).filter(|_| !prev_ident) {
            // A raw string: r"…", r#"…"#, br#"…"#.
            i += prefix + hashes + 1;
            while i < c.len() {
                if c[i] == '"' && (0..hashes).all(|h| c.get(i + 1 + h) == Some(&'#')) {
                    i += 1 + hashes;
                    break;
                }
                i += 1;
            }
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' {
            if c.get(i + 1) == Some(&'\\') {
                // An escaped character literal: '\n', '\'', '\u{1b}'.
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
                out.push_str("' '");
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
                out.push_str("' '");
            } else {
                // A lifetime or a label.
                out.push('\'');
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The code without its `#[cfg(test)]` items (a test module, a test-only function or
/// import): each is cut from the attribute to the end of its item — the `;` or the
/// closing `}` at its own nesting level. Expects code without comments and literals.
fn strip_test_items(code: &str) -> String {
    const ATTR: &str = "#[cfg(test)]";
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(at) = rest.find(ATTR) {
        out.push_str(&rest[..at]);
        let item = &rest[at + ATTR.len()..];
        let mut depth = 0i32;
        let mut end = item.len();
        for (k, ch) in item.char_indices() {
            match ch {
                '(' | '[' | '{' => depth += 1,
                ')' | ']' => depth -= 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = k + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// The first path segment of each tree of a use-tree starting at `s`: `a::b` → [a],
/// `{a, b::{c, d}, e}` → [a, b, e], `*` and `self` → nothing.
fn heads(s: &str) -> Vec<String> {
    let s = s.trim_start();
    if let Some(group) = s.strip_prefix('{') {
        let mut found = Vec::new();
        let mut depth = 0;
        let mut start = 0;
        for (k, ch) in group.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    found.extend(heads(&group[start..k]));
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    found.extend(heads(&group[start..k]));
                    start = k + 1;
                }
                _ => {}
            }
        }
        return found;
    }
    let name: String = s.chars().take_while(|c| is_ident(*c)).collect();
    if name.is_empty() || name == "self" {
        Vec::new()
    } else {
        vec![name]
    }
}

/// The top-level modules named by `code` (comments, literals and test items already
/// removed) of the module at `path`: `crate::NAME`, `crate::{…}` and `super::` chains
/// that reach the crate root.
fn dependencies(code: &str, path: &[String]) -> BTreeSet<String> {
    let mut deps = BTreeSet::new();
    let starts_path = |i: usize| i == 0 || !is_ident(code[..i].chars().next_back().unwrap());
    for (i, _) in code.match_indices("crate::") {
        if starts_path(i) {
            deps.extend(heads(&code[i + "crate::".len()..]));
        }
    }
    for (i, _) in code.match_indices("super::") {
        if !starts_path(i) || code[..i].ends_with("super::") {
            continue;
        }
        let mut rest = &code[i..];
        let mut up = 0;
        while let Some(r) = rest.strip_prefix("super::") {
            up += 1;
            rest = r.trim_start();
        }
        if up >= path.len() {
            // At the crate root: the next segments are top-level modules.
            deps.extend(heads(rest));
        }
    }
    deps
}

/// The dependencies of one source file's text (see the module documentation).
fn file_dependencies(text: &str, path: &[String]) -> BTreeSet<String> {
    dependencies(&strip_test_items(&strip_comments_and_literals(text)), path)
}

/// The child modules a file declares under `#[cfg(test)]` in files of their own
/// (`#[cfg(test)] mod tests;`): test code, skipped like a test item written inline.
fn test_module_files(text: &str) -> Vec<String> {
    const ATTR: &str = "#[cfg(test)]";
    let code = strip_comments_and_literals(text);
    let mut out = Vec::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find(ATTR) {
        rest = &rest[at + ATTR.len()..];
        let mut words = rest.split_whitespace();
        let mut w = words.next();
        if w.is_some_and(|w| w == "pub" || w.starts_with("pub(")) {
            w = words.next();
        }
        if w == Some("mod") {
            if let Some(name) = words.next().and_then(|n| n.strip_suffix(';')) {
                out.push(name.to_string());
            }
        }
    }
    out
}

/// Every `.rs` file under `src` with its module path.
fn source_files(src: &Path) -> Vec<(std::path::PathBuf, Vec<String>)> {
    let mut files = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let file = entry.unwrap().path();
            if file.is_dir() {
                stack.push(file);
            } else if file.extension().is_some_and(|e| e == "rs") {
                let path = module_path(src, &file);
                files.push((file, path));
            }
        }
    }
    files
}

/// Top-level module → the other top-level modules it imports, for the crate at `src`.
/// The crate root is not a node; test modules in files of their own are skipped.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let files = source_files(src);
    let mut test_modules: Vec<Vec<String>> = Vec::new();
    for (file, path) in &files {
        let text = std::fs::read_to_string(file).unwrap();
        for name in test_module_files(&text) {
            test_modules.push([path.clone(), vec![name]].concat());
        }
    }
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (file, path) in &files {
        if test_modules.iter().any(|t| path.starts_with(t)) {
            continue;
        }
        let Some(top) = path.first().cloned() else {
            continue;
        };
        let text = std::fs::read_to_string(file).unwrap();
        let deps = file_dependencies(&text, path);
        g.entry(top.clone())
            .or_default()
            .extend(deps.into_iter().filter(|d| *d != top));
    }
    // Only names that are modules of this crate (not the root's own items).
    let modules: BTreeSet<String> = g.keys().cloned().collect();
    for deps in g.values_mut() {
        deps.retain(|d| modules.contains(d));
    }
    g
}

/// A cycle of the graph, if any (depth-first search over the modules that exist).
fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        g: &BTreeMap<String, BTreeSet<String>>,
        m: &str,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == m) {
            let mut c = path[i..].to_vec();
            c.push(m.to_string());
            return Some(c);
        }
        if done.contains(m) {
            return None;
        }
        path.push(m.to_string());
        for d in g
            .get(m)
            .into_iter()
            .flatten()
            .filter(|d| g.contains_key(*d))
        {
            if let Some(c) = visit(g, d, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    g.keys()
        .find_map(|m| visit(g, m, &mut Vec::new(), &mut done))
}

fn names(list: &[&str]) -> BTreeSet<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[test]
fn no_crate_has_import_cycles() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for crate_src in CRATES {
        let g = graph(&root.join(crate_src));
        assert!(g.len() > 3, "{crate_src}: modules not found");
        assert_eq!(cycle(&g), None, "{crate_src}: import cycle");
    }
    // The check finds a cycle when there is one.
    let mut g = BTreeMap::new();
    g.insert("a".to_string(), names(&["b"]));
    g.insert("b".to_string(), names(&["c"]));
    g.insert("c".to_string(), names(&["a"]));
    assert_eq!(
        cycle(&g),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}

#[test]
fn leaf_modules_import_nothing_from_the_crate() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let g = graph(&root.join("crates/dpcrane-core/src"));
    for leaf in ["quantity", "numeric", "jet", "text", "random"] {
        assert_eq!(g[leaf], BTreeSet::new(), "{leaf} must stay a leaf");
    }
    // The CLI's error type is the vocabulary of every other CLI module.
    let g = graph(&root.join("crates/dpcrane-cli/src"));
    assert_eq!(g["error"], BTreeSet::new(), "error must stay a leaf");
}

/// The graph sees every form of import: plain paths, grouped and nested imports over
/// several lines, `super::` to the crate root; and skips comments, literals and test
/// items.
#[test]
fn every_import_form_is_read() {
    let top = ["m".to_string()];
    let nested = ["m".to_string(), "n".to_string()];
    let deps = |text: &str, path: &[String]| file_dependencies(text, path);
    assert_eq!(deps("use crate::a::B;", &top), names(&["a"]));
    assert_eq!(
        deps("use crate::{a, b::c, d::{e, f::{g, h}}, self, *};", &top),
        names(&["a", "b", "d"])
    );
    assert_eq!(
        deps(
            "pub(crate) use crate::{\n    a::{self, B},\n    c::D,\n};\nfn f() { crate::e::g(); }",
            &top
        ),
        names(&["a", "c", "e"])
    );
    // `super::` from a top-level module is the crate root; from a submodule it is the
    // module itself unless it climbs far enough.
    assert_eq!(deps("use super::{a, b::C};", &top), names(&["a", "b"]));
    assert_eq!(deps("use super::{a, b::C};", &nested), BTreeSet::new());
    assert_eq!(deps("use super::super::a::B;", &nested), names(&["a"]));
    // Not code: comments, doc comments, strings, raw strings, characters, identifiers
    // that end in `crate`, and what only the tests use.
    let skipped = r####"
        // crate::a
        /// [`crate::b`]
        /* crate::c /* nested */ crate::d */
        const S: &str = "crate::e \" crate::f";
        const R: &str = r#"crate::g "quoted" "#;
        const C: char = '"';
        fn f<'a>(x: &'a str) -> &'a str { my_crate::h(x) }
        #[cfg(test)]
        use crate::i;
        #[cfg(test)]
        mod tests {
            use crate::j;
            fn k() { let _ = [crate::l::M; 2]; }
        }
        use crate::kept;
    "####;
    assert_eq!(deps(skipped, &top), names(&["kept"]));
}

/// A test module in a file of its own (`#[cfg(test)] mod tests;`) is test code: found
/// through its declaration, whatever the attribute's spacing or the module's visibility;
/// a module declared without the attribute is not.
#[test]
fn test_modules_in_their_own_files_are_found() {
    let text = "mod a;\n#[cfg(test)]\nmod tests;\n#[cfg(test)] pub(crate) mod more;\n// #[cfg(test)] mod c;\n#[cfg(test)]\nmod inline {}\n";
    assert_eq!(test_module_files(text), ["tests", "more"]);
}

/// The fields of a `Scenario`: its sections.
const SCENARIO_SECTIONS: [&str; 8] = [
    "crane",
    "task",
    "limits",
    "search",
    "planner",
    "control",
    "plant",
    "obstacles",
];

/// The source the planners compose in: they take a `Problem` and `PlanOptions` and call
/// each other with edited options, never with an edited scenario.
const PLANNER_SOURCES: [&str; 2] = [
    "crates/dpcrane-core/src/optimal",
    "crates/dpcrane-core/src/plan.rs",
];

/// Where code (without comments, literals and test items) edits a scenario, as snippets:
/// an assignment (`=`, `+=`, …) to a path through one of [`SCENARIO_SECTIONS`]
/// (`x.planner.duration = None`, `x.limits.trolley_jerk = None`), a `&mut` borrow of such
/// a path (`&mut x.limits`), a `Scenario { … }` literal (the struct update of a clone)
/// or a `&mut Scenario`. A textual rule: it reads field names, not types, so the
/// planners' own structs edit their fields named like a section (`PlanOptions::search`)
/// through methods (`PlanOptions::with_upper`).
fn scenario_edits(code: &str) -> Vec<String> {
    let c: Vec<char> = code.chars().collect();
    let text = |a: usize, b: usize| c[a..b.min(c.len())].iter().collect::<String>();
    let mut out = Vec::new();
    for i in (1..c.len()).filter(|&i| c[i] == '.') {
        let word: String = c[i + 1..].iter().take_while(|&&ch| is_ident(ch)).collect();
        if !SCENARIO_SECTIONS.contains(&word.as_str()) {
            continue;
        }
        // The receiver: an identifier, a call or an index right before the dot.
        if !(is_ident(c[i - 1]) || c[i - 1] == ')' || c[i - 1] == ']') {
            continue;
        }
        // The rest of the path: `.field`s and `[index]`es.
        let mut j = i + 1 + word.chars().count();
        loop {
            if c.get(j) == Some(&'.') && c.get(j + 1).is_some_and(|&ch| is_ident(ch)) {
                j += 1;
                while c.get(j).is_some_and(|&ch| is_ident(ch)) {
                    j += 1;
                }
            } else if c.get(j) == Some(&'[') {
                let mut depth = 0;
                while let Some(&ch) = c.get(j) {
                    j += 1;
                    depth += match ch {
                        '[' => 1,
                        ']' => -1,
                        _ => 0,
                    };
                    if depth == 0 {
                        break;
                    }
                }
            } else {
                break;
            }
        }
        // A method call is not a field path (`x.limits.get(q)`).
        if c.get(j) == Some(&'(') {
            continue;
        }
        let mut k = j;
        while c.get(k).is_some_and(|ch| ch.is_whitespace()) {
            k += 1;
        }
        let op: String = text(k, k + 2);
        let assigned = (op.starts_with('=') && !op.starts_with("=="))
            || ["+=", "-=", "*=", "/="].contains(&op.as_str());
        // `&mut` before the receiver (an identifier path `a.b`).
        let mut r = i;
        while r > 0 && (is_ident(c[r - 1]) || c[r - 1] == '.') {
            r -= 1;
        }
        let before = text(r.saturating_sub(6), r);
        let borrowed = before.trim_end().ends_with("&mut");
        if assigned || borrowed {
            out.push(text(r, j).trim().to_string());
        }
    }
    // A literal, not a return type (`-> Scenario {`) or an `impl Scenario {`.
    for (at, _) in code.match_indices("Scenario") {
        let after = code[at + "Scenario".len()..].trim_start();
        let before = code[..at].trim_end();
        let word_start = !code[..at].ends_with(is_ident);
        if word_start
            && after.starts_with('{')
            && !before.ends_with("->")
            && !before.ends_with("impl")
        {
            out.push("Scenario {".to_string());
        }
    }
    if code.contains("&mut Scenario") {
        out.push("&mut Scenario".to_string());
    }
    out
}

/// Every `.rs` file at or under `path`.
fn rust_files(path: &Path) -> Vec<std::path::PathBuf> {
    if path.is_file() {
        return vec![path.to_path_buf()];
    }
    source_files(path).into_iter().map(|(f, _)| f).collect()
}

/// No planner composes by cloning and editing a `Scenario` (issue 27): the planners in
/// `optimal/` (its certification included) and `plan.rs` take a problem and explicit
/// options. The rule finds the edits it names and only those.
#[test]
fn planners_do_not_edit_a_scenario() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    let mut files = 0;
    for src in PLANNER_SOURCES {
        for file in rust_files(&root.join(src)) {
            let text = std::fs::read_to_string(&file).unwrap();
            // Test modules in files of their own build their scenarios as they like.
            let name = file.file_stem().unwrap().to_string_lossy().to_string();
            let parent = file.parent().unwrap();
            let test_file = std::fs::read_dir(parent).unwrap().any(|e| {
                let p = e.unwrap().path();
                p.extension().is_some_and(|x| x == "rs")
                    && test_module_files(&std::fs::read_to_string(&p).unwrap()).contains(&name)
            });
            if test_file {
                continue;
            }
            files += 1;
            let code = strip_test_items(&strip_comments_and_literals(&text));
            for e in scenario_edits(&code) {
                found.push(format!("{}: {e}", file.display()));
            }
        }
    }
    assert!(files > 20, "planner sources not found ({files} files)");
    assert!(found.is_empty(), "scenario edits in planners: {found:#?}");
    // The rule sees each form of edit, and not reads, comparisons or method calls.
    let edits = scenario_edits(
        "let mut f = s.clone();\nf.planner.duration = None;\nf.search.upper *= 2.0;\n\
         g(&mut f.limits);\nlet t = Scenario { plant: P, ..s.clone() };\n\
         fn h(s: &mut Scenario) {}\nx.limits.values[q] = None;\n\
         fn k(s: &Scenario) -> Scenario { s.with_ideal_plant() }\nimpl Scenario {}\n",
    );
    assert_eq!(
        edits,
        [
            "f.planner.duration",
            "f.search.upper",
            "f.limits",
            "x.limits.values[q]",
            "Scenario {",
            "&mut Scenario"
        ]
    );
    let reads = "let d = s.planner.duration;\nif s.limits.trolley_jerk == None {}\n\
                 let l = p.limits.get(q);\nlet u = o.search.upper.max(d);\nlet v = &s.limits;\n";
    assert_eq!(scenario_edits(reads), Vec::<String>::new());
}
