//! Raw bytes, read as lossy UTF-8, through the front end: parse, check,
//! lower, compile and the state checks (`porl::compile`), then the report
//! drawn as the CLI draws it; and the formatter (`porl fmt`) on the same
//! text. Errors are answers; a panic, an abort, a stack overflow, a timeout
//! or unbounded memory is a bug, and so is a formatter that refuses a file
//! that parses or changes its own output.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    porl_fuzz::one_thread();
    let src = String::from_utf8_lossy(data);
    let _ = porl_fuzz::front_end(&src, &[]);
    porl_fuzz::formatter(&src);
});
