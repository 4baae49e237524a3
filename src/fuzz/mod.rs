//! Kiln's fuzz harness: every loader of user files, fed mutated inputs, without a GPU.
//!
//! `kiln-fuzz TARGET` (`scripts/fuzz.sh TARGET MINUTES`) runs one target for as long as asked;
//! `tests/fuzz.rs` runs a bounded slice of each in the test suite, and replays every input that
//! ever crashed a loader (`tests/fuzz/regressions/<target>/`).
//!
//! **Why a mutation loop of Kiln's own, not cargo-fuzz or cargo-afl.** Kiln builds on the one
//! stable toolchain: cargo-fuzz needs a nightly compiler, and cargo-afl a second, instrumented
//! build of the whole crate graph (wgpu, egui, naga) plus AFL++ itself, which would more than
//! double the test suite's build on a 2-core CI machine. This harness is built with the tests,
//! draws every choice from a seeded generator through `arbitrary::Unstructured` (so a CI slice
//! is reproducible from its seed), and runs each input in-process behind `catch_unwind`.
//!
//! **What stands in for coverage.** Without instrumentation there is no edge coverage. Two things
//! take its place: the mutations know the formats (TOML, JSON and WGSL tokens, `.glb` chunk
//! lengths, image header fields; `mutate.rs`), and an input whose error message has a shape not
//! seen before joins the corpus. Kiln's loaders name what they checked in their messages, so a
//! new message is a new path through the checks (`driver::message_shape`).
//!
//! **What counts as a failure:** a panic, an abort (the allocator's limit included: see
//! `alloc.rs`), or one input running longer than 10 s.

pub mod alloc;
pub mod driver;
pub mod input;
pub mod mutate;
pub mod targets;

pub use input::FuzzInput;
pub use targets::Target;
