//! Errors of the SPH solver.

/// What can go wrong in set-up or during a run. Every variant names the cause and,
/// during a run, the time.
#[derive(Debug, thiserror::Error)]
pub enum FluidError {
    /// A switch or choice that cannot be taken (a boolean, printed as `true`/`false`).
    #[error("invalid fluid setting `{field}` = {value}: {reason}")]
    InvalidChoice {
        /// The setting, as named in the case file.
        field: String,
        /// Its value, as the case file writes it.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A configuration value is outside its range.
    #[error("invalid fluid setting `{field}` = {value}: {reason}")]
    InvalidConfig {
        /// The setting, as named in the case file.
        field: String,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// A fluid particle rose above the height up to which the wall particles were kept.
    #[error("at t = {time} s fluid particle {index} rose to {height:.4} m above the bottom, above the walls' reach of {reach} m (the wall particles beyond it were left out; raise `fluid.wall_reach` or remove it)")]
    ReachExceeded {
        /// Time \[s\].
        time: f64,
        /// Index of the particle (in the current order).
        index: usize,
        /// Its height above the bottom \[m\].
        height: f64,
        /// The reach \[m\].
        reach: f64,
    },
    /// A fluid particle left the tank.
    #[error("at t = {time} s fluid particle {index} left the tank (at x = {x:.4} m, y = {y:.4} m)")]
    ParticleEscaped {
        /// Time \[s\].
        time: f64,
        /// Index of the particle (in the current order).
        index: usize,
        /// Its first coordinate \[m\].
        x: f64,
        /// Its second coordinate \[m\].
        y: f64,
    },
    /// A value became NaN or infinite.
    #[error("at t = {time} s the {quantity} of fluid particle {index} is not finite")]
    NonFinite {
        /// Time \[s\].
        time: f64,
        /// What became non-finite.
        quantity: &'static str,
        /// The particle.
        index: usize,
    },
    /// A forced time step breaks the stability limit.
    #[error("at t = {time} s the forced time step {dt} s exceeds the stability limit {limit} s ({which})")]
    TimeStepTooLarge {
        /// Time \[s\].
        time: f64,
        /// The forced step \[s\].
        dt: f64,
        /// The limit \[s\].
        limit: f64,
        /// Which limit binds (acoustic, viscous, body force).
        which: &'static str,
    },
    /// An input (roll kinematics) is not finite.
    #[error("input `{name}` = {value} is not finite")]
    BadInput {
        /// The input.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A liquid model refused a setting or a parameter value (the message names it).
    #[error("{0}")]
    Invalid(String),
    /// A variable that is not a settable parameter of the liquid.
    #[error("variable {index} of the {model} liquid is not a settable parameter")]
    NotAParameter {
        /// The liquid model's name.
        model: &'static str,
        /// The variable's index.
        index: usize,
    },
    /// An SPH tank of a dimension other than 2 or 3.
    #[error("dimension {0} is neither 2 nor 3")]
    BadDimension(u8),
    /// The solver's thread pool could not be started.
    #[error("cannot start {threads} solver threads: {source}")]
    Threads {
        /// The threads asked for.
        threads: usize,
        /// The cause.
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    /// A value became non-finite or a step failed in a model without particles.
    #[error("at t = {time} s {message}")]
    StepFailed {
        /// Time \[s\].
        time: f64,
        /// What happened.
        message: String,
    },
    /// A serialised state could not be read.
    #[error("cannot read a serialised fluid state: {0}")]
    BadState(String),
    /// Writing a snapshot failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}
