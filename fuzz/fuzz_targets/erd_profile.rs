//! `erd_profile`: see `roadwear_fuzz::check_erd`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| roadwear_fuzz::check_erd(data));
