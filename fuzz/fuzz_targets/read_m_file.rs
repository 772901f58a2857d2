//! Fuzzes the `.m` controller-file reader: any text is an error or a controller, never a panic;
//! a controller that is read writes back and reads back equal.

#![no_main]

use libfuzzer_sys::fuzz_target;
use servolab::export::controller_files::MFile;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(file) = MFile::parse(text, Some("gslead.m")) {
        let written = file.to_text(0.04);
        assert_eq!(MFile::parse(&written, None).expect("servolab reads what it wrote"), file);
    }
});
