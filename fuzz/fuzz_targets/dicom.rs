//! Fuzzes the DICOM series reader: the input is one or more files separated by
//! `lipvol_io::DICOM_SEPARATOR`; any bytes must give a volume or an error, never a panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = lipvol_io::fuzz_read(lipvol_io::Format::Dicom, data);
});
