//! The model's typed errors: each names the parameter or input and the numbers involved.

use thiserror::Error;

/// Something the model cannot compute, with the data that explains why.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter is out of its physical range (non-positive mass, NaN, ...).
    #[error("model parameter `{name}` = {value}: expected {expected}")]
    InvalidParameter {
        name: String,
        value: f64,
        expected: String,
    },
    /// The state matrix has an eigenvalue with non-negative real part: the parameter set
    /// does not give a damped, stable bogie-track system.
    #[error(
        "the bogie-track system is not asymptotically stable: eigenvalue {re:.4e} {im:+.4e}i \
         (mode dominated by `{dof}`); check {parameters}"
    )]
    Unstable {
        re: f64,
        im: f64,
        dof: String,
        parameters: String,
    },
    /// The eigenvalue computation or a linear solve failed (a singular or ill-conditioned
    /// system).
    #[error("ill-posed bogie-track system: {what}; check {parameters}")]
    IllPosed { what: String, parameters: String },
    /// The requested run is not possible (zero realisations, speed out of range, ...).
    #[error("{what} = {value}: expected {expected}")]
    InvalidRequest {
        what: String,
        value: String,
        expected: String,
    },
    /// Input series of the time-domain solvers do not fit together.
    #[error("input series: {0}")]
    Input(String),
}

pub(crate) fn invalid_request(
    what: &str,
    value: impl std::fmt::Display,
    expected: &str,
) -> ModelError {
    ModelError::InvalidRequest {
        what: what.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}
