//! Reading a controller's parameters file as the kind a command needs: a file of the other
//! controller's kind is named as such, with the commands that read it.

use std::path::Path;

use biped_sim::params::ParamsError;
use biped_sim::WalkParams;

use crate::walking::IlqrParams;

/// Why a parameters file could not be read as the kind a command needs.
#[derive(Debug)]
pub enum KindError {
    /// The file did not read (missing, malformed or invalid), and is no file of the other
    /// kind either: the reader's error.
    Params(ParamsError),
    /// The file is the other controller's kind: the message, naming the flag and the command.
    OtherKind(String),
}

/// The standard controller's parameters file given to `flag` of `command`.
pub fn read_standard(flag: &str, command: &str, path: &Path) -> Result<WalkParams, KindError> {
    WalkParams::read(path).map_err(|e| {
        if matches!(e, ParamsError::Read { .. }) || IlqrParams::read(path).is_err() {
            return KindError::Params(e);
        }
        KindError::OtherKind(format!(
            "{flag}: {} is an iLQR controller parameters file (alpha, step, horizon), read by \
             `biped ilqr-walk --params` and `biped robustness --ilqr`; `{command}` needs a \
             standard-controller parameters file ([controller] kind = \"standard\"), as \
             `biped walk` and `biped tune` write it",
            path.display()
        ))
    })
}

/// The iLQR controller's parameters file given to `flag` of `command`.
pub fn read_ilqr(flag: &str, command: &str, path: &Path) -> Result<IlqrParams, KindError> {
    IlqrParams::read(path).map_err(|e| {
        if matches!(e, ParamsError::Read { .. }) || WalkParams::read(path).is_err() {
            return KindError::Params(e);
        }
        KindError::OtherKind(format!(
            "{flag}: {} is a standard-controller parameters file ([controller] kind = \
             \"standard\"), read by `biped walk --params`, `biped tune --from` and `biped \
             robustness --standard`; `{command}` needs an iLQR controller parameters file \
             (q0, dq0, alpha, step, horizon), as `biped ilqr-tune` writes it",
            path.display()
        ))
    })
}
