use thiserror::Error;

#[derive(Debug, Error)]
pub enum CoreError {
    /// Bad input: one line naming the field, the value and the allowed range.
    #[error("{0}")]
    Config(String),
    /// The state became NaN or infinite, or diverged far beyond any winder's motion.
    #[error(
        "the state diverged (non-finite, or beyond 1 km, 1 km/s or 1 GN) in the sample after \
         t = {time} s; last state: {state}"
    )]
    NonFinite { time: f64, state: String },
    /// The fixed step is outside the stability region of the integrator.
    #[error("{0}")]
    Unstable(String),
}
