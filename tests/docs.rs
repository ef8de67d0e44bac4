//! The documentation against the code: the key reference in docs/scenarios.md is generated from
//! the scenario types and the validator's ranges, the embedded default's comments state the same
//! ranges, the README stays a front page, and every relative link and anchor in the README and
//! docs/ resolves. `PATHREEL_BLESS=1 cargo test --test docs` rewrites the key table.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use pathreel::scenario::{key_reference, key_table_markdown};

const BEGIN: &str = "<!-- keys:begin: generated from the scenario types and the validator (PATHREEL_BLESS=1 cargo test --test docs rewrites it) -->";
const END: &str = "<!-- keys:end -->";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_key_table_is_generated_from_the_validators_source() {
    let path = root().join("docs/scenarios.md");
    let text = read(&path);
    let (before, rest) = text
        .split_once(BEGIN)
        .unwrap_or_else(|| panic!("{} has no line {BEGIN}", path.display()));
    let (current, after) = rest
        .split_once(END)
        .unwrap_or_else(|| panic!("{} has no line {END}", path.display()));
    let wanted = format!("\n{}", key_table_markdown().unwrap());
    if current == wanted {
        return;
    }
    if std::env::var_os("PATHREEL_BLESS").is_some() {
        std::fs::write(&path, format!("{before}{BEGIN}{wanted}{END}{after}")).unwrap();
        return;
    }
    panic!(
        "the key table in {} differs from the scenario types and the validator's ranges \
         (PATHREEL_BLESS=1 cargo test --test docs rewrites it)",
        path.display()
    );
}

/// A doc comment's `Default X.` names the value the embedded default has.
#[test]
fn doc_comments_name_the_defaults_in_force() {
    let keys = key_reference().unwrap();
    assert!(keys.len() > 50, "{} keys", keys.len());
    for k in keys {
        let Some(said) = &k.doc_default else { continue };
        let actual = k.default.trim_matches('"');
        let agree = match (said.parse::<f64>(), actual.parse::<f64>()) {
            (Ok(a), Ok(b)) => a == b,
            _ => {
                said.trim_matches('`') == actual || said.replace(' ', "") == actual.replace(' ', "")
            }
        };
        assert!(
            agree,
            "`{}`: its doc says Default {said}, the default is {}",
            k.key, k.default
        );
    }
}

/// Lines of `[section]` in a TOML text, up to the next header.
fn section_lines<'a>(text: &'a str, section: &str) -> Vec<&'a str> {
    let header = format!("[{section}]");
    text.lines()
        .skip_while(|l| l.trim() != header)
        .skip(1)
        .take_while(|l| !l.starts_with('['))
        .collect()
}

/// The comment that belongs to line `at`: upward over the keys given just above it (a comment
/// shared by several keys) and then the comment lines; for a key only mentioned in a comment,
/// the comment lines below it too.
fn comment_block(lines: &[&str], at: usize) -> String {
    let is_key = |l: &str| !l.starts_with('#') && l.contains(" = ");
    let mentioned_only = lines[at].starts_with('#');
    let mut start = at;
    while !mentioned_only && start > 0 && is_key(lines[start - 1]) {
        start -= 1;
    }
    while start > 0 && lines[start - 1].starts_with('#') {
        start -= 1;
    }
    let mut end = at;
    while mentioned_only && end + 1 < lines.len() && lines[end + 1].starts_with('#') {
        end += 1;
    }
    lines[start..=end].join("\n")
}

#[test]
fn the_embedded_default_states_every_key_and_its_range() {
    let text = read(&root().join("assets/scenarios/article.toml"));
    let mut wrong = Vec::new();
    for k in key_reference().unwrap() {
        // A nested table's keys are under its own header: `[control.mppi.CostCritic]`.
        let (section, name) = k.key.rsplit_once('.').unwrap();
        let lines = section_lines(&text, section);
        let at = if k.default == "absent" {
            lines
                .iter()
                .position(|l| l.starts_with('#') && l.contains(name))
        } else {
            lines
                .iter()
                .position(|l| l.starts_with(&format!("{name} =")))
        };
        let Some(at) = at else {
            wrong.push(format!("[{section}] does not give or mention `{name}`"));
            continue;
        };
        if k.range.is_empty() {
            continue;
        }
        let interval = k.range.trim_start_matches("each ");
        let block = comment_block(&lines, at);
        if !block.contains(interval) {
            wrong.push(format!(
                "the comment of `{}` does not state its range {interval}",
                k.key
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "assets/scenarios/article.toml:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_readme_is_a_front_page() {
    let readme = read(&root().join("README.md"));
    let lines = readme.lines().count();
    assert!(
        lines <= 150,
        "README.md has {lines} lines: at most 150, the rest in docs/"
    );
    for wanted in ["cargo run --release", "cargo test --release", "I want to"] {
        assert!(readme.contains(wanted), "README.md lacks {wanted:?}");
    }
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// Every anchor a Markdown file's headings make, duplicates numbered as GitHub numbers them.
fn anchors(text: &str) -> Vec<String> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = Vec::new();
    for line in prose_lines(text) {
        let Some(heading) = line.strip_prefix('#') else {
            continue;
        };
        let heading = heading.trim_start_matches('#');
        if !heading.starts_with(' ') {
            continue;
        }
        let base = slug(&heading.replace('`', ""));
        let n = seen.entry(base.clone()).or_insert(0);
        out.push(if *n == 0 {
            base.clone()
        } else {
            format!("{base}-{n}")
        });
        *n += 1;
    }
    out
}

/// The lines outside fenced code blocks.
fn prose_lines(text: &str) -> Vec<&str> {
    let mut fenced = false;
    text.lines()
        .filter(|l| {
            if l.trim_start().starts_with("```") {
                fenced = !fenced;
                return false;
            }
            !fenced
        })
        .collect()
}

/// The targets of the Markdown links and images in `text`, outside code.
fn link_targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in prose_lines(text) {
        // Inline code spans are not links.
        let prose: String = line.split('`').step_by(2).collect::<Vec<_>>().join(" ");
        let mut rest = prose.as_str();
        while let Some(at) = rest.find("](") {
            rest = &rest[at + 2..];
            let end = rest.find(')').unwrap_or(rest.len());
            out.push(
                rest[..end]
                    .split_whitespace()
                    .next()
                    .unwrap_or("")
                    .to_string(),
            );
            rest = &rest[end..];
        }
    }
    out
}

fn markdown_files() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md"), root().join("CHANGELOG.md")];
    let mut dirs = vec![root().join("docs")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "md") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_relative_link_and_anchor_resolves() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for file in markdown_files() {
        let text = read(&file);
        for target in link_targets(&text) {
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            checked += 1;
            let (path, anchor) = target.split_once('#').unwrap_or((&target, ""));
            let resolved = if path.is_empty() {
                file.clone()
            } else {
                file.parent().unwrap().join(path)
            };
            let name = file.strip_prefix(root()).unwrap().display().to_string();
            if !resolved.exists() {
                broken.push(format!("{name}: {target} (no such file)"));
                continue;
            }
            if !anchor.is_empty() && resolved.extension().is_some_and(|e| e == "md") {
                let found = anchors(&read(&resolved));
                if !found.iter().any(|a| a == anchor) {
                    broken.push(format!("{name}: {target} (no heading makes #{anchor})"));
                }
            }
        }
    }
    assert!(
        checked > 30,
        "only {checked} links found: is the parser still finding them?"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn slugs_follow_githubs_rule() {
    assert_eq!(
        slug("Logs: a real robot beside the simulation"),
        "logs-a-real-robot-beside-the-simulation"
    );
    assert_eq!(slug("Exit codes"), "exit-codes");
    assert_eq!(
        anchors("# A\n## A\n```\n# not a heading\n```\n"),
        ["a", "a-1"]
    );
    assert_eq!(
        link_targets("see [x](docs/a.md#b) and `[y](not/a/link)` ![i](p.png)"),
        ["docs/a.md#b", "p.png"]
    );
}
