//! Fuzzes the metaimage reader: any bytes must give a volume or an error, never a panic, an abort or
//! an allocation beyond the limit.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = lipvol_io::fuzz_read(lipvol_io::Format::parse("metaimage").expect("a format"), data);
});
