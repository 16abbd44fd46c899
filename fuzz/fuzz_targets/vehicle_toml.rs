//! `vehicle_toml`: see `roadwear_fuzz::check_vehicle`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| roadwear_fuzz::check_vehicle(data));
