//! Reading a controller's parameters file as the kind a command needs: a file of the other
//! controller's kind is named as such, with the commands that read it.

use std::path::{Path, PathBuf};

use biped_sim::params::ParamsError;
use biped_sim::WalkParams;

use crate::walking::IlqrParams;

/// The kind of a controller's parameters file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamsKind {
    /// The standard controller's ([`WalkParams`], `[controller] kind = "standard"`).
    Standard,
    /// The iLQR controller's ([`IlqrParams`]: q0, dq0, alpha, step, horizon).
    Ilqr,
}

/// Why a parameters file could not be read as the kind a command needs.
#[derive(Debug)]
pub enum KindError {
    /// The file did not read (missing, malformed or invalid), and is no file of the other
    /// kind either: the reader's error.
    Params(ParamsError),
    /// The file is the other controller's kind.
    OtherKind {
        /// The file.
        path: PathBuf,
        /// The kind it is.
        found: ParamsKind,
    },
}

/// The standard controller's parameters file at `path`.
pub fn read_standard(path: &Path) -> Result<WalkParams, KindError> {
    WalkParams::read(path).map_err(|e| {
        if matches!(e, ParamsError::Read { .. }) || IlqrParams::read(path).is_err() {
            return KindError::Params(e);
        }
        KindError::OtherKind {
            path: path.to_path_buf(),
            found: ParamsKind::Ilqr,
        }
    })
}

/// The iLQR controller's parameters file at `path`.
pub fn read_ilqr(path: &Path) -> Result<IlqrParams, KindError> {
    IlqrParams::read(path).map_err(|e| {
        if matches!(e, ParamsError::Read { .. }) || WalkParams::read(path).is_err() {
            return KindError::Params(e);
        }
        KindError::OtherKind {
            path: path.to_path_buf(),
            found: ParamsKind::Standard,
        }
    })
}
