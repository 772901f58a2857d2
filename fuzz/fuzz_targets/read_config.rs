//! Fuzzes the run configuration: any TOML text is an error or a validated configuration, never
//! a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;
use servolab::pipeline::config::RunConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(config) = RunConfig::from_toml_str(text) {
        config.validate().ok();
    }
});
