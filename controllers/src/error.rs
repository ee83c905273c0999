//! The error every part of the controller returns when built with impossible parameters: the
//! key that holds the value, what it must be, and what it was.

/// Errors from building a controller with impossible parameters.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ControllerError {
    /// A parameter outside its range.
    #[error("`{field}` must be {requirement} (got {value})")]
    Invalid {
        /// The key that holds it.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// What it was.
        value: f64,
    },
    /// A computation asked of an arm it does not apply to.
    #[error("{what} needs {needs}: this arm has {joints} joints on {axes} task axes")]
    NotApplicable {
        /// The computation.
        what: &'static str,
        /// What it needs of the arm.
        needs: &'static str,
        /// The arm's joint count.
        joints: usize,
        /// The task's axis count.
        axes: usize,
    },
}

/// `value` if it is finite and > 0; else the error naming `field`.
pub(crate) fn require_positive(field: &'static str, value: f64) -> Result<f64, ControllerError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ControllerError::Invalid {
            field,
            requirement: "a finite number > 0",
            value,
        })
    }
}
