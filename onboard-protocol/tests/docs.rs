//! `docs/protocol.md` against the code: every `frame` block must be the
//! bytes the code encodes for the example of that name, every example must
//! be in the document, and the `layouts` block must be the code's layouts
//! and seeds. So the document cannot go stale.

mod support;

use std::collections::BTreeMap;

use onboard_protocol::wire::{Message, REQUEST_LAYOUTS, RESPONSE_LAYOUTS};
use onboard_protocol::{Request, Response};
use support::examples::{self, hex};

fn document() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    std::fs::read_to_string(path).expect("docs/protocol.md")
}

/// The fenced blocks of `doc` whose info string starts with `kind`:
/// (the rest of the info string, the block's lines).
fn blocks<'a>(doc: &'a str, kind: &str) -> Vec<(&'a str, Vec<&'a str>)> {
    let mut out = Vec::new();
    let mut lines = doc.lines();
    while let Some(line) = lines.next() {
        let Some(info) = line.strip_prefix("```") else {
            continue;
        };
        let body: Vec<&str> = lines
            .by_ref()
            .take_while(|l| !l.starts_with("```"))
            .collect();
        if let Some(name) = info.strip_prefix(kind) {
            out.push((name.trim(), body));
        }
    }
    out
}

/// The `raw` and `wire` fields of a frame block (continuation lines start
/// with a space), as hex strings.
fn fields(lines: &[&str]) -> BTreeMap<String, String> {
    let mut out: BTreeMap<String, String> = BTreeMap::new();
    let mut current = None;
    for line in lines {
        if line.starts_with(' ') {
            let key = current.clone().expect("a continuation line after a field");
            let value = out.get_mut(&key).unwrap();
            value.push(' ');
            value.push_str(line.trim());
        } else if let Some((key, value)) = line.split_once(' ') {
            current = Some(key.to_owned());
            out.insert(key.to_owned(), value.trim().to_owned());
        }
    }
    out
}

#[test]
fn the_frame_examples_are_what_the_code_encodes() {
    let doc = document();
    let documented = blocks(&doc, "frame");
    let all = examples::all();
    for (name, lines) in &documented {
        let example = all.iter().find(|e| e.name == *name).unwrap_or_else(|| {
            panic!("docs/protocol.md shows `{name}`, which the code has no example of")
        });
        let f = fields(lines);
        assert_eq!(
            f.get("raw"),
            Some(&hex(&example.raw())),
            "raw bytes of `{name}` in docs/protocol.md"
        );
        assert_eq!(
            f.get("wire"),
            Some(&hex(&example.wire())),
            "wire bytes of `{name}` in docs/protocol.md"
        );
    }
    for example in &all {
        assert!(
            documented.iter().any(|(name, _)| *name == example.name),
            "docs/protocol.md has no example of `{}`",
            example.name
        );
    }
}

#[test]
fn the_layout_table_is_the_codes() {
    let doc = document();
    let layouts = blocks(&doc, "layouts");
    assert_eq!(layouts.len(), 1, "one layouts block");
    let mut expected = Vec::new();
    for (id, layout) in REQUEST_LAYOUTS.iter().enumerate() {
        expected.push(format!(
            "request  {id:>2}  {:08x}  {layout}",
            Request::SEEDS[id]
        ));
    }
    for (id, layout) in RESPONSE_LAYOUTS.iter().enumerate() {
        expected.push(format!(
            "response {id:>2}  {:08x}  {layout}",
            Response::SEEDS[id]
        ));
    }
    assert_eq!(layouts[0].1, expected);
}

/// The size rule in the text (`tests/wire.rs` checks it against the code).
#[test]
fn the_upload_size_rule_is_stated() {
    assert!(document().contains("takes 22 + 4n bytes on the wire"));
    let walk = examples::get("request.upload_walk").wire().len();
    let kick = examples::get("request.upload_kick").wire().len();
    let reply = examples::get("response.uploaded").wire().len();
    let text = document().replace('\n', " ");
    assert!(text.contains(&format!(
        "15 walking values: {walk} bytes; 22 kicking values: {kick} bytes"
    )));
    assert!(text.contains(&format!("The reply `Uploaded` takes {reply} bytes")));
}
