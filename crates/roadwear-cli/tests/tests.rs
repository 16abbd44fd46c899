//! The `roadwear` binary run as a user runs it, in one test binary (as ripgrep's
//! `tests/tests.rs`): each module is one family of commands, `util` what they share.
//! The file formats are tested where they live, in `roadwear-io`.

mod util;

mod layouts;
mod network;
mod report;
mod road;
mod road_like;
mod segments;
mod sensitivity;
mod shard;
mod study;
mod tables;
mod vehicle;
