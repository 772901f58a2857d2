//! The export stage: everything servolab writes to disk, and how.
//!
//! | concern | module | entry point |
//! | --- | --- | --- |
//! | one file, atomically | [`atomic`] | [`atomic::write_atomic`] |
//! | a whole output folder, all or nothing | [`transaction`] | [`transaction::OutputTransaction`] |
//! | model files (`model.json`) | [`model_file`] | [`model_file::ModelFile`] |
//! | controller files (`.m`, design JSON) | [`controller_files`] | [`controller_files::MFile`], [`controller_files::DesignFile`] |
//!
//! Reading lives beside writing for each format, so a file servolab writes is always one it reads
//! back to the same values (tests check the round trips).

pub mod atomic;
pub mod controller_files;
mod m_script;
pub mod model_file;
pub mod transaction;

pub use atomic::{Overwrite, write_atomic};
