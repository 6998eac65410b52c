//! The pages quote what the code defines: the protocol version, the checkpoint file names, the
//! presets' table and the dump rule. A page that falls behind the code fails here, where a
//! reader would otherwise trust it.

use gaitmap_master::run::checkpoint;
use gaitmap_rundir::config::{Preset, RunConfig, MOST_DUMPS};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The README and every page of docs/, with their names (the changelog keeps history, so it
/// quotes old versions on purpose and is not among them).
fn pages() -> Vec<(String, String)> {
    let mut pages = vec![("README.md".to_string(), read(&root().join("README.md")))];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    for path in docs {
        let name = format!("docs/{}", path.file_name().unwrap().to_string_lossy());
        pages.push((name, read(&path)));
    }
    pages
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The word after each occurrence of `marker` in `text`, up to a character `end` accepts.
fn after<'a>(text: &'a str, marker: &str, end: impl Fn(char) -> bool + Copy) -> Vec<&'a str> {
    text.match_indices(marker)
        .map(|(i, _)| {
            let rest = &text[i + marker.len()..];
            &rest[..rest.find(end).unwrap_or(rest.len())]
        })
        .collect()
}

#[test]
fn every_page_names_the_protocol_version_the_code_speaks() {
    let mut quoted = 0;
    for (name, text) in pages() {
        for marker in ["protocol ", "protocol version "] {
            for word in after(&text, marker, |c: char| !c.is_ascii_digit()) {
                if word.is_empty() {
                    continue;
                }
                quoted += 1;
                assert_eq!(
                    word,
                    gaitmap_proto::PROTOCOL_VERSION.to_string(),
                    "{name} says protocol {word}; the code speaks {}",
                    gaitmap_proto::PROTOCOL_VERSION
                );
            }
        }
    }
    assert!(quoted >= 2, "the pages name the protocol version: {quoted}");
}

#[test]
fn every_checkpoint_name_on_a_page_is_one_the_master_writes() {
    assert_eq!(checkpoint::file_name(4), "checkpoint-00000004.bin");
    let mut quoted = 0;
    for (name, text) in pages() {
        let names = after(&text, "checkpoint-", |c: char| {
            c == '`' || c.is_whitespace() || c == ')'
        });
        for stem in names {
            let Some(number) = stem.strip_suffix(".bin") else {
                continue;
            };
            quoted += 1;
            match number {
                "*" | "NNNNNNNN" => {}
                digits => {
                    let generation: u64 = digits.parse().unwrap_or_else(|_| {
                        panic!("{name}: checkpoint-{digits}.bin is no checkpoint's name")
                    });
                    assert_eq!(
                        format!("checkpoint-{digits}.bin"),
                        checkpoint::file_name(generation),
                        "{name}"
                    );
                }
            }
        }
    }
    assert!(quoted >= 3, "the pages name the checkpoints: {quoted}");
}

/// The numbers of a table cell ("40,000,000 (ends at 40,001,430)" gives 40000000 first).
fn first_number(cell: &str) -> u64 {
    let digits: String = cell
        .trim()
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == ',')
        .filter(|c| *c != ',')
        .collect();
    digits
        .parse()
        .unwrap_or_else(|_| panic!("no number in {cell:?}"))
}

#[test]
fn the_preset_table_of_building_maps_is_the_presets() {
    let page = read(&root().join("docs/building-maps.md"));
    let mut rows = 0;
    for (preset, name) in [
        (Preset::Quick, "`quick`"),
        (Preset::Paper20k, "`paper-20k`"),
        (Preset::Paper40k, "`paper-40k`"),
    ] {
        let row = page
            .lines()
            .find(|l| l.starts_with(&format!("| {name}")))
            .unwrap_or_else(|| panic!("docs/building-maps.md has no row for {name}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let config = RunConfig::preset(preset);
        let quoted = [1, 2, 3, 4, 5].map(|i| first_number(cells[i + 1]));
        let actual = [
            config.niches as u64,
            config.cvt_samples as u64,
            config.engine.batch_size as u64,
            config.engine.budget,
            config.engine.dump_period,
        ];
        assert_eq!(quoted, actual, "{row}");
        rows += 1;
    }
    assert_eq!(rows, 3);
    assert!(
        page.contains(&format!("at most {MOST_DUMPS} dumps before the final one")),
        "docs/building-maps.md states the fitted dump period's rule"
    );
}

/// Every Rust source of the workspace's crates, with string continuations (`\` at a line's end
/// and the next line's indentation) joined, so a message reads as the user sees it.
fn rust_sources() -> String {
    let mut text = String::new();
    let mut dirs: Vec<PathBuf> = [
        "adapt",
        "cli",
        "common",
        "experiments",
        "master",
        "proto",
        "rundir",
        "worker",
    ]
    .iter()
    .map(|c| root().join(c).join("src"))
    .collect();
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                text.push_str(&read(&path));
            }
        }
    }
    let mut joined = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(i) = rest.find("\\\n") {
        joined.push_str(&rest[..i]);
        rest = rest[i + 2..].trim_start();
    }
    joined.push_str(rest);
    joined
}

#[test]
fn every_message_the_troubleshooting_page_quotes_is_one_the_code_writes() {
    let page = read(&root().join("docs/troubleshooting.md"));
    let code = rust_sources();
    let mut quoted = 0;
    for row in page.lines().filter(|l| l.starts_with("| `")) {
        let cell = row.split(" | ").next().unwrap().trim_start_matches("| ");
        // The cell's backticked fragments: `a` ... `b`, a message read without its values. A
        // fragment may itself hold backticks (`resume`), so the cell is split at "` ... `".
        for fragment in cell
            .trim_matches('`')
            .split("` ... `")
            .map(|f| f.replace("\\|", "|"))
        {
            quoted += 1;
            assert!(
                code.contains(&fragment),
                "docs/troubleshooting.md quotes {fragment:?}, which no message of the code holds"
            );
        }
    }
    assert!(quoted >= 20, "the page quotes {quoted} messages");
}
