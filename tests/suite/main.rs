//! The integration tests, one module per file, as one test binary: one link
//! instead of one per file, and one GPU device whose pipelines every test
//! shares (`common::gpu`), so a kernel variant is JIT-compiled once per run.
//! `cargo test --release NAME` still picks tests by name (`cli::`, `tiles::`, …).

mod common;

mod allocation;
mod allocation_paths;
mod allocation_proxy;
mod alpha;
mod canonical_1d;
mod clearcoat;
mod cli;
mod compare;
mod drivers;
mod environment;
mod glass;
mod gpu;
mod hostile;
mod layers;
mod lights;
mod loader;
mod manual;
mod merge;
mod near_field;
mod normals;
mod optimal;
mod overlap;
mod path;
mod portability;
mod precision;
mod punctual;
mod python;
mod ray_query;
mod self_test;
mod solve;
mod specular;
mod speed_guard;
mod stress;
mod terminator;
mod tiles;
mod twins;
mod variants;
mod viewer;
