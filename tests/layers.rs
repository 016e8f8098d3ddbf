//! Layer check: no module of `src/` refers to a module of a higher layer (`crate::X` paths in code;
//! comments, doc links, strings and `#[cfg(test)]` items are not looked at, and neither is `super::`).
//!
//! The order, lowest first; a module may use its own layer and every layer below it:
//!
//! 0. foundation: error, deadline, budget (small shared leaves: the core's error type, the
//!    planning deadline, the memory budget)
//! 1. geometry
//! 2. graph
//! 3. coordination
//! 4. planner
//! 5. documents: scenario, result, validate, map_hash, decode (the input and output documents,
//!    their validation with the field paths its messages name, the maps' content hash, JSON
//!    decoding that names the field reached)
//! 6. comparison, render, sample_maps (the three planners side by side, drawings, built-in maps;
//!    all of them read or build documents)
//! 7. store
//! 8. fleet
//! 9. api (the HTTP service)
//! 10. cli (the command line; it starts the server, so it may use api, and api may not use cli)
//!
//! The documents sit above the core: the core's types belong to the lowest layer that needs them,
//! and the documents translate to and from them at the edge, so a core module (geometry, graph,
//! coordination, planner) that names `scenario`, `result` or `validate` is an upward reference.
//! Same-layer references are free.
//!
//! Today's upward references are listed in [`DEBT`]; the test fails on any new one and on any
//! entry of the list that no longer occurs, so the list can only shrink.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

const LAYERS: &[&[&str]] = &[
    &["error", "deadline", "budget"],
    &["geometry"],
    &["graph"],
    &["coordination"],
    &["planner"],
    &["scenario", "result", "validate", "map_hash", "decode"],
    &["comparison", "render", "sample_maps"],
    &["store"],
    &["fleet"],
    &["api"],
    &["cli"],
];

/// The crate root's re-exports (`crate::Scenario` and so on) and the modules they come from.
const ROOT_REEXPORTS: &[(&str, &str)] = &[
    ("FieldPath", "error"),
    ("InvalidInput", "error"),
    ("PlanError", "error"),
    ("PlanResult", "result"),
    ("Scenario", "scenario"),
];

/// Upward references allowed for now (file, module it uses). Remove an entry when its reference goes.
///
/// Most are the core reading the scenario document and writing the result document; they go as
/// the core gets its own types and the documents convert to and from them.
const DEBT: &[(&str, &str)] = &[
    // debt: the fleet planner reads the Scenario (algorithm, robots, sequence).
    ("src/planner/fleet.rs", "scenario"),
    // debt: the planner's entry point returns the PlanResult document and its parts.
    ("src/planner/mod.rs", "result"),
    // debt: the planner's entry point takes the Scenario document.
    ("src/planner/mod.rs", "scenario"),
    // debt: the planner's entry point validates the scenario itself (validate_scenario).
    ("src/planner/mod.rs", "validate"),
    // debt: penalty coordination reads the Scenario (robots, parameters, sequence).
    ("src/planner/penalty.rs", "scenario"),
    // debt: placement builds result::RobotPlan values (status, trajectory points).
    ("src/planner/placement.rs", "result"),
    // debt: placement reads the Scenario's robots.
    ("src/planner/placement.rs", "scenario"),
    // debt: the report builds the result document's RobotPlan, Summary and Objective.
    ("src/planner/report.rs", "result"),
    // debt: the report reads the scenario's Robot.
    ("src/planner/report.rs", "scenario"),
    // debt: a reservation's route is returned as result::RobotPlan.
    ("src/planner/reservation.rs", "result"),
    // debt: a reservation's route is planned from a Scenario.
    ("src/planner/reservation.rs", "scenario"),
    // debt: a reservation's fleet is validated in the planner (validate_fleet).
    ("src/planner/reservation.rs", "validate"),
    // debt: the team metrics build the result document's conflicts, λ2 history and relay suggestions.
    ("src/planner/team.rs", "result"),
    // debt: the team metrics read the scenario's Parameters and Robot.
    ("src/planner/team.rs", "scenario"),
];

/// One `crate::X` reference in code.
struct Reference {
    file: String,
    line: usize,
    from: String,
    to: String,
}

#[test]
fn lower_layers_never_use_higher_ones() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    files.sort();
    assert!(files.len() > 50, "found only {} files under src/", files.len());

    let layer_of = |module: &str| LAYERS.iter().position(|layer| layer.contains(&module));
    let mut failures = Vec::new();
    let mut references = Vec::new();
    for path in &files {
        let relative = path
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let Some(from) = top_module(&relative) else {
            continue;
        };
        if layer_of(&from).is_none() {
            failures.push(format!(
                "{relative}: module `{from}` is in no layer; add it to LAYERS"
            ));
            continue;
        }
        let text = fs::read_to_string(path).unwrap();
        for (line, to) in crate_references(&text) {
            if layer_of(&to).is_none() {
                failures.push(format!(
                    "{relative}:{line}: `crate::{to}` is in no layer; add it to LAYERS"
                ));
                continue;
            }
            references.push(Reference {
                file: relative.clone(),
                line,
                from: from.clone(),
                to,
            });
        }
    }

    let mut counts: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut debt_seen = BTreeSet::new();
    let mut upward = 0;
    for reference in references
        .iter()
        .filter(|reference| reference.from != reference.to)
    {
        let (from, to) = (
            layer_of(&reference.from).unwrap(),
            layer_of(&reference.to).unwrap(),
        );
        *counts.entry((from, to)).or_default() += 1;
        if from >= to {
            continue;
        }
        upward += 1;
        let key = (reference.file.as_str(), reference.to.as_str());
        if DEBT.contains(&key) {
            debt_seen.insert(key);
        } else {
            failures.push(format!(
                "{}:{}: `{}` (layer {from}) uses `{}` (layer {to}), a higher layer",
                reference.file, reference.line, reference.from, reference.to
            ));
        }
    }
    for entry in DEBT {
        if !debt_seen.contains(entry) {
            failures.push(format!(
                "{}: no longer uses `{}`; remove the entry from DEBT",
                entry.0, entry.1
            ));
        }
    }

    let name = |layer: usize| LAYERS[layer].join("/");
    let cross: usize = counts.values().sum();
    eprintln!(
        "cross-module references: {cross} ({upward} upward, {} allowed as debt)",
        debt_seen.len()
    );
    for (&(from, to), count) in &counts {
        let direction = if from < to { "  UPWARD" } else { "" };
        eprintln!("  {count:4}  {} -> {}{direction}", name(from), name(to));
    }
    assert!(
        failures.is_empty(),
        "layer check failed:\n{}",
        failures.join("\n")
    );
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|extension| extension == "rs") {
            out.push(path);
        }
    }
}

/// `src/graph/search.rs` -> `graph`, `src/validate.rs` -> `validate`; the crate roots have none.
fn top_module(relative: &str) -> Option<String> {
    let first = relative.strip_prefix("src/")?.split('/').next()?;
    let module = first.strip_suffix(".rs").unwrap_or(first);
    (module != "lib" && module != "main").then(|| module.to_string())
}

/// The modules named by `crate::X` paths in the code of `text` outside `#[cfg(test)]` items, with
/// their line numbers (from 1).
fn crate_references(text: &str) -> Vec<(usize, String)> {
    let code = blank_comments_and_literals(text);
    let test_lines = cfg_test_lines(&code);
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut found = Vec::new();
    for (index, line) in code.lines().enumerate() {
        if test_lines.contains(&index) {
            continue;
        }
        let mut rest = line;
        let mut offset = 0;
        while let Some(at) = rest.find("crate::") {
            let before = line[..offset + at].chars().next_back();
            let name: String = rest[at + 7..].chars().take_while(|&c| is_ident(c)).collect();
            if !before.is_some_and(|c| is_ident(c) || c == '$') && !name.is_empty() {
                let module = ROOT_REEXPORTS
                    .iter()
                    .find(|(item, _)| *item == name)
                    .map_or(name.clone(), |(_, module)| module.to_string());
                found.push((index + 1, module));
            }
            offset += at + 7;
            rest = &line[offset..];
        }
    }
    found
}

/// `text` with comments and the contents of string and character literals replaced by spaces
/// (line breaks kept, so line numbers stay).
fn blank_comments_and_literals(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        let prev = i.checked_sub(1).map(|j| chars[j]);
        if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(chars[i]));
                    i += 1;
                }
            }
        } else if c == 'r'
            && matches!(next, Some('"') | Some('#'))
            && (!prev.is_some_and(is_ident)
                || (prev == Some('b') && !i.checked_sub(2).is_some_and(|j| is_ident(chars[j]))))
            && {
                let hashes = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
                chars.get(i + 1 + hashes) == Some(&'"')
            }
        {
            let hashes = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
            let opening = 2 + hashes;
            out.extend(std::iter::repeat_n(' ', opening));
            i += opening;
            while i < chars.len() {
                if chars[i] == '"'
                    && chars[i + 1..].iter().take(hashes).filter(|&&h| h == '#').count() == hashes
                {
                    out.extend(std::iter::repeat_n(' ', 1 + hashes));
                    i += 1 + hashes;
                    break;
                }
                out.push(blank(chars[i]));
                i += 1;
            }
        } else if c == '"' {
            out.push(' ');
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < chars.len() {
                    out.push(blank(chars[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c == '\'' && (next == Some('\\') || chars.get(i + 2) == Some(&'\'')) {
            // A character literal ('x', '\n', '\u{7f}'); a lifetime has no closing quote.
            out.push(' ');
            i += 1;
            if chars.get(i) == Some(&'\\') {
                out.push(' ');
                i += 1;
            }
            while i < chars.len() && chars[i] != '\'' {
                out.push(' ');
                i += 1;
            }
            out.push(' ');
            i += 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// Line indices (from 0) covered by items marked `#[cfg(test)]` in `code` (already blanked): from
/// the attribute to the item's closing brace, or to its `;` when it has no body.
fn cfg_test_lines(code: &str) -> BTreeSet<usize> {
    let mut lines = BTreeSet::new();
    let mut search_from = 0;
    while let Some(found) = code[search_from..].find("#[cfg(test)]") {
        let start = search_from + found;
        let mut depth = 0usize;
        let mut end = code.len();
        for (offset, c) in code[start + "#[cfg(test)]".len()..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        end = start + "#[cfg(test)]".len() + offset;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = start + "#[cfg(test)]".len() + offset;
                    break;
                }
                _ => {}
            }
        }
        let first = code[..start].matches('\n').count();
        let last = code[..end].matches('\n').count();
        lines.extend(first..=last);
        search_from = end.max(start + 1);
    }
    lines
}
