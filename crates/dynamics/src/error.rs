use thiserror::Error;

#[derive(Debug, Error)]
pub enum CoreError {
    /// Bad input: one line naming the field, the value and the allowed range.
    #[error("{0}")]
    Config(String),
    /// The state became NaN or infinite.
    #[error("non-finite state at t = {time} s: {state}")]
    NonFinite { time: f64, state: String },
    /// The fixed step is outside the stability region of the integrator.
    #[error("{0}")]
    Unstable(String),
}
