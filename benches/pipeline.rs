//! End-to-end benches: loading and validating a vehicle file and computing
//! its `trike check` summary, against the bare TOML parse of the same text as
//! the in-process baseline.

#![allow(clippy::unwrap_used, clippy::expect_used)]

/// The `trike` binary's allocator, so that the figures are the command's
/// (docs/decisions/0004-allocator.md).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;

fn bench_check(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/vehicles/research_2f1r.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let mut g = c.benchmark_group("check_research_2f1r");
    g.bench_function("baseline_toml_parse", |b| {
        b.iter(|| black_box(text.parse::<toml::Table>().is_ok()))
    });
    g.bench_function("spec_parse_validate", |b| {
        b.iter(|| black_box(trikelab::spec::parse_str(&text, &path).is_ok()))
    });
    g.bench_function("spec_and_summary", |b| {
        b.iter(|| {
            let v = trikelab::spec::parse_str(&text, &path);
            black_box(
                v.map(|v| trikelab::check::summarize(&v).mechanisms.len())
                    .ok(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench_check);
criterion_main!(benches);
