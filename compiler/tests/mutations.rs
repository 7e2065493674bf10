//! Robustness: mutated versions of the flagship spec never make the compiler panic, and every
//! error they get is located inside the file (`specs/ship_landing.yaml:LINE:COL`).
//!
//! A property test applies one to three random mutations — deleted, duplicated or swapped lines,
//! swapped or copied tokens, truncation, random bytes inserted or replaced (including bytes that
//! are not UTF-8) — and runs the bytes through `decode_source` and `compile_source`, the path of
//! `mpcgen check`; a mutated spec that still compiles is also rendered (the path of `generate`).
//! Exhaustive tests delete, duplicate and cut at every line. The random test is seeded, so a
//! failure reproduces; its report shows the smallest failing list of mutations.

use std::cell::Cell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// The name the spec is given in diagnostics.
const NAME: &str = "specs/ship_landing.yaml";
const CASES: u32 = 500;
const SEED: [u8; 32] = *b"mpcgen mutations of ship_landing";

fn flagship() -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(NAME)).unwrap()
}

/// One edit of the spec's bytes. Indices are taken modulo the current number of lines, tokens or
/// bytes, so every mutation applies to any text.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    SwapTokens(usize, usize),
    SwapAdjacentTokens(usize),
    CopyToken { from: usize, to: usize },
    DeleteToken(usize),
    Truncate(usize),
    InsertByte(usize, u8),
    ReplaceByte(usize, u8),
}

/// Byte ranges of the lines, each with its `\n`.
fn lines(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < b.len() {
        out.push((start, b.len()));
    }
    out
}

/// Byte ranges of the tokens: runs of `[A-Za-z0-9_.]`, or any other single non-space byte.
fn tokens(b: &[u8]) -> Vec<(usize, usize)> {
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'.';
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_whitespace() {
            i += 1;
        } else if word(b[i]) {
            let s = i;
            while i < b.len() && word(b[i]) {
                i += 1;
            }
            out.push((s, i));
        } else {
            out.push((i, i + 1));
            i += 1;
        }
    }
    out
}

/// `b` with the ranges `r1` and `r2` (disjoint, `r1` first) exchanged.
fn swap_ranges(b: &[u8], r1: (usize, usize), r2: (usize, usize)) -> Vec<u8> {
    let (r1, r2) = if r1.0 <= r2.0 { (r1, r2) } else { (r2, r1) };
    let mut out = Vec::with_capacity(b.len());
    out.extend_from_slice(&b[..r1.0]);
    out.extend_from_slice(&b[r2.0..r2.1]);
    out.extend_from_slice(&b[r1.1..r2.0]);
    out.extend_from_slice(&b[r1.0..r1.1]);
    out.extend_from_slice(&b[r2.1..]);
    out
}

fn splice(b: &[u8], r: (usize, usize), with: &[u8]) -> Vec<u8> {
    [&b[..r.0], with, &b[r.1..]].concat()
}

fn apply(b: &[u8], m: &Mutation) -> Vec<u8> {
    let ls = lines(b);
    let ts = tokens(b);
    match *m {
        Mutation::DeleteLine(i) if !ls.is_empty() => splice(b, ls[i % ls.len()], b""),
        Mutation::DuplicateLine(i) if !ls.is_empty() => {
            let r = ls[i % ls.len()];
            let mut line = b[r.0..r.1].to_vec();
            if line.last() != Some(&b'\n') {
                line.push(b'\n');
            }
            splice(b, (r.0, r.0), &line)
        }
        Mutation::SwapLines(i, j) if !ls.is_empty() => {
            let (a, c) = (ls[i % ls.len()], ls[j % ls.len()]);
            if a == c {
                b.to_vec()
            } else {
                swap_ranges(b, a, c)
            }
        }
        Mutation::SwapTokens(i, j) if !ts.is_empty() => {
            let (a, c) = (ts[i % ts.len()], ts[j % ts.len()]);
            if a == c {
                b.to_vec()
            } else {
                swap_ranges(b, a, c)
            }
        }
        Mutation::SwapAdjacentTokens(i) if ts.len() >= 2 => {
            let k = i % (ts.len() - 1);
            swap_ranges(b, ts[k], ts[k + 1])
        }
        Mutation::CopyToken { from, to } if !ts.is_empty() => {
            let f = ts[from % ts.len()];
            splice(b, ts[to % ts.len()], &b[f.0..f.1])
        }
        Mutation::DeleteToken(i) if !ts.is_empty() => splice(b, ts[i % ts.len()], b""),
        Mutation::Truncate(i) => b[..i % (b.len() + 1)].to_vec(),
        Mutation::InsertByte(i, x) => splice(b, (i % (b.len() + 1), i % (b.len() + 1)), &[x]),
        Mutation::ReplaceByte(i, x) if !b.is_empty() => {
            let k = i % b.len();
            splice(b, (k, k + 1), &[x])
        }
        _ => b.to_vec(),
    }
}

fn byte() -> impl Strategy<Value = u8> {
    prop_oneof![
        any::<u8>(),
        // Bytes that mean something to YAML or to the expression language.
        prop::sample::select(b":-[]{},\"'#&*!|>%@`\n\t ()+*/^.0123456789eE\\".to_vec()),
        // Bytes that are never valid UTF-8, or start a multi-byte sequence.
        prop::sample::select(vec![0x00, 0x80, 0xc3, 0xe2, 0xf0, 0xfe, 0xff]),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let i = || any::<usize>();
    prop_oneof![
        i().prop_map(Mutation::DeleteLine),
        i().prop_map(Mutation::DuplicateLine),
        (i(), i()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (i(), i()).prop_map(|(a, b)| Mutation::SwapTokens(a, b)),
        i().prop_map(Mutation::SwapAdjacentTokens),
        (i(), i()).prop_map(|(from, to)| Mutation::CopyToken { from, to }),
        i().prop_map(Mutation::DeleteToken),
        i().prop_map(Mutation::Truncate),
        (i(), byte()).prop_map(|(a, x)| Mutation::InsertByte(a, x)),
        (i(), byte()).prop_map(|(a, x)| Mutation::ReplaceByte(a, x)),
    ]
}

/// What happened to one input.
#[derive(Debug, PartialEq, Eq)]
enum Outcome {
    Compiled,
    Rejected,
}

/// Compiles `bytes` as `check` does (and renders the crate if it compiles); `Err` on a panic or
/// on an error that is not located inside the file.
fn run(bytes: &[u8]) -> Result<Outcome, String> {
    let owned = bytes.to_vec();
    let r = catch_unwind(AssertUnwindSafe(move || {
        let compiled = mpcgen::syntax::decode_source(Path::new(NAME), owned)
            .map_err(mpcgen::Diagnostics::from)
            .and_then(mpcgen::compile_source);
        if let Ok(c) = &compiled {
            // Rendering errors are not spec errors; only a panic counts here.
            let _ = mpcgen::emit::render(c);
        }
        compiled
    }));
    let text = String::from_utf8_lossy(bytes);
    let compiled = match r {
        Ok(c) => c,
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            return Err(format!("panic: {msg}\n--- input ---\n{text}"));
        }
    };
    let d = match compiled {
        Ok(_) => return Ok(Outcome::Compiled),
        Err(d) => d,
    };
    if d.errors.is_empty() {
        return Err(format!("rejected with no error\n--- input ---\n{text}"));
    }
    for e in &d.errors {
        let short = e.short();
        let bad = |why: &str| Err(format!("{why}: {short}\n--- input ---\n{text}"));
        let Some(src) = &e.source else {
            return bad("error without its file");
        };
        let Some(span) = e.span else {
            return bad("error without a location");
        };
        if span.start > src.text.len() || span.end > src.text.len() {
            return bad(&format!(
                "span {}..{} outside the file of {} bytes",
                span.start,
                span.end,
                src.text.len()
            ));
        }
        let (line, col) = e.line_col().expect("span and source are set");
        let line_len = src
            .text
            .split('\n')
            .nth(line.wrapping_sub(1))
            .map(|l| l.chars().count());
        if line == 0 || col == 0 || line_len.is_none_or(|n| col > n + 1) {
            return bad(&format!("line {line}, column {col} is not in the file"));
        }
        if !short.starts_with(&format!("{NAME}:{line}:{col}: error[mpcgen::")) {
            return bad("the diagnostic does not start with `file:line:col: error[mpcgen::`");
        }
        if e.message.trim().is_empty() {
            return bad("empty message");
        }
    }
    Ok(Outcome::Rejected)
}

#[test]
fn the_flagship_itself_compiles() {
    assert_eq!(run(&flagship()), Ok(Outcome::Compiled));
}

#[test]
fn mutations_never_panic_and_errors_are_located() {
    let original = flagship();
    // `MPCGEN_MUTATION_SEED=<n>` explores other cases, `MPCGEN_MUTATION_CASES=<n>` more of them.
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let mut seed = SEED;
    if let Some(n) = env("MPCGEN_MUTATION_SEED") {
        seed[..8].copy_from_slice(&n.to_le_bytes());
    }
    let cases = env("MPCGEN_MUTATION_CASES").map_or(CASES, |n| n as u32);
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed));
    let rejected = Cell::new(0u32);
    let total = Cell::new(0u32);
    let strategy = prop::collection::vec(mutation(), 1..=3);
    let result = runner.run(&strategy, |muts| {
        let mut b = original.clone();
        for m in &muts {
            b = apply(&b, m);
        }
        let outcome = run(&b).map_err(TestCaseError::fail)?;
        total.set(total.get() + 1);
        if outcome == Outcome::Rejected {
            rejected.set(rejected.get() + 1);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // The mutations must actually break specs most of the time, or the test proves little.
    let (rejected, total) = (rejected.get(), total.get());
    assert_eq!(total, cases);
    eprintln!("{rejected} of {total} mutated specs rejected, all with located errors");
    assert!(
        rejected * 4 >= total,
        "only {rejected} of {total} mutated specs were rejected"
    );
}

#[test]
fn deleting_or_duplicating_any_line_never_panics() {
    let original = flagship();
    let n = lines(&original).len();
    assert!(n > 100);
    let mut failures = Vec::new();
    for i in 0..n {
        for m in [Mutation::DeleteLine(i), Mutation::DuplicateLine(i)] {
            if let Err(e) = run(&apply(&original, &m)) {
                failures.push(format!("{m:?}: {}", e.lines().next().unwrap_or("")));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn cutting_the_spec_after_any_line_never_panics() {
    let original = flagship();
    let mut failures = Vec::new();
    for (_, end) in lines(&original) {
        // Cut at the end of the line, and in the middle of it.
        for cut in [end, end.saturating_sub(7)] {
            if let Err(e) = run(&original[..cut]) {
                failures.push(format!(
                    "cut at byte {cut}: {}",
                    e.lines().next().unwrap_or("")
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_mutation_helpers_do_what_they_say() {
    let b = b"a: 1\nb: [x, y]\n";
    assert_eq!(apply(b, &Mutation::DeleteLine(0)), b"b: [x, y]\n");
    assert_eq!(
        apply(b, &Mutation::DuplicateLine(1)),
        b"a: 1\nb: [x, y]\nb: [x, y]\n"
    );
    assert_eq!(apply(b, &Mutation::SwapLines(0, 1)), b"b: [x, y]\na: 1\n");
    // Tokens: a : 1 b : [ x , y ]
    assert_eq!(tokens(b).len(), 10);
    assert_eq!(apply(b, &Mutation::SwapTokens(0, 2)), b"1: a\nb: [x, y]\n");
    assert_eq!(
        apply(b, &Mutation::SwapAdjacentTokens(6)),
        b"a: 1\nb: [,x y]\n"
    );
    assert_eq!(
        apply(b, &Mutation::CopyToken { from: 2, to: 6 }),
        b"a: 1\nb: [1, y]\n"
    );
    assert_eq!(apply(b, &Mutation::DeleteToken(1)), b"a 1\nb: [x, y]\n");
    assert_eq!(apply(b, &Mutation::Truncate(3)), b"a: ");
    assert_eq!(
        apply(b, &Mutation::InsertByte(1, 0xff)),
        b"a\xff: 1\nb: [x, y]\n"
    );
    assert_eq!(
        apply(b, &Mutation::ReplaceByte(3, b'%')),
        b"a: %\nb: [x, y]\n"
    );
}

/// Found by the property test (seed 1, 5000 cases: the flagship cut after the `-` of a list
/// item): a YAML error at the very end of the file gets the span `len..len + 1`, one byte past
/// the end, and miette then draws the offending line without its label.
#[test]
fn a_yaml_error_at_the_end_of_the_file_is_inside_the_file() {
    let text = b"name: x\n-";
    assert_eq!(run(text), Ok(Outcome::Rejected));
}
