//! Integration tests of lipvol-io (one test binary; modules by format).

mod common;
mod dicom;
mod dispatch;
mod independent_nrrd;
mod mapped;
mod metaimage;
mod nifti;
mod npy;
mod nrrd;
mod raw;
mod real_data;
mod robustness;
mod tiff;
mod vti;
