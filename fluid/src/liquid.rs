//! The [`Liquid`] trait: what every liquid model of the tank offers the co-simulation.
//!
//! A liquid model is driven by the tank's roll (`phi`, `phi'`, `phi''` at the start of a
//! step and their rates over it, [`RollKinematics`]) and answers with the moment it puts
//! on the tank about the roll axis O, full depth, counter-clockwise positive. Everything
//! else a model reports (energy, work, free-surface elevation, particle counts) is one of
//! its [`LiquidVariable`]s, read by index.
//!
//! One generic adapter (`LiquidComponent<L: Liquid>` in the co-simulation crate) owns the
//! component's inputs, value references, input derivatives, the step-mean moment and the
//! state encoding, so adding a liquid model is one file implementing this trait plus one
//! case-file entry.
//!
//! # State
//! [`Liquid::save`] returns the model's complete state as a serde value; restoring it and
//! repeating a step gives the same bits. Checkpoints and FMU states encode it with one
//! binary encoding ([`encode_state`], [`decode_state`]): a versioned envelope naming the
//! model around the serde value in `postcard`, which writes an `f64` as its eight bytes,
//! so a state survives a round trip through disk to the bit.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::FluidError;

/// The roll of the tank over one step: the values at the step's start and their rates of
/// change over the step (first-order input derivatives; zero when held).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RollKinematics {
    /// `phi` \[rad\], `phi'` \[rad/s\], `phi''` \[rad/s^2\] at the step's start.
    pub value: [f64; 3],
    /// Their rates over the step \[per s\].
    pub slope: [f64; 3],
}

impl RollKinematics {
    /// Kinematics held at `value` over the step.
    pub fn held(value: [f64; 3]) -> Self {
        Self { value, slope: [0.0; 3] }
    }

    /// The kinematics `tau` seconds into the step.
    pub fn at(&self, tau: f64) -> [f64; 3] {
        [0, 1, 2].map(|k| self.value[k] + self.slope[k] * tau)
    }
}

/// What a liquid variable is for, as the component interface sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VariableKind {
    /// Read by the coupler after each step (and written to the time series).
    Output,
    /// Readable for diagnostics only.
    Local,
    /// Set before initialisation, constant during the run.
    Parameter,
}

/// One variable of a liquid model beside its inputs and `Q_fluid`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiquidVariable {
    /// Name, unique within the model (`"energy"`, `"work_fluid"`, ...).
    pub name: &'static str,
    /// What it is for.
    pub kind: VariableKind,
    /// SI unit in FMI's notation (`"J"`, `"N.m"`), empty if none.
    pub unit: &'static str,
    /// A sentence on what it is.
    pub description: &'static str,
}

impl LiquidVariable {
    /// An output.
    pub const fn output(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self { name, kind: VariableKind::Output, unit, description }
    }
    /// An output named as one of the tank's interface variables
    /// ([`slosh_coupler::interface`]), with its name and unit.
    pub const fn interface_output(v: slosh_coupler::interface::InterfaceVariable, description: &'static str) -> Self {
        Self::output(v.name, v.unit, description)
    }
    /// A local (diagnostic) variable.
    pub const fn local(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self { name, kind: VariableKind::Local, unit, description }
    }
    /// A parameter.
    pub const fn parameter(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self { name, kind: VariableKind::Parameter, unit, description }
    }
}

/// A model of the liquid in the rolling tank.
///
/// Life cycle: construct from the model's settings, optionally set parameters, then
/// [`Liquid::initialize`] at the start time with the tank's roll, then [`Liquid::advance`]
/// step by step. The moment and the variables describe the state at the model's current
/// time, under the kinematics at the end of the last step; setting new inputs does not
/// change them (no direct feedthrough).
pub trait Liquid: Send {
    /// The complete state, enough to repeat a step bit for bit.
    type State: Clone + Send + Serialize + DeserializeOwned + 'static;

    /// The model's name in case files and messages (`"sph"`, `"linear_sloshing"`).
    fn model_name(&self) -> &'static str;

    /// The model's variables beside the roll inputs and `Q_fluid`, in the order
    /// [`Liquid::variable`] and [`Liquid::set_parameter`] index them.
    fn variables(&self) -> &[LiquidVariable];

    /// The value of variable `index` of [`Liquid::variables`].
    fn variable(&self, index: usize) -> f64;

    /// Sets parameter `index` before initialisation; models without parameters refuse.
    fn set_parameter(&mut self, index: usize, value: f64) -> Result<(), FluidError> {
        let _ = value;
        Err(FluidError::NotAParameter { model: self.model_name(), index })
    }

    /// Whether the model follows the kinematics' rates within a step; a model that does
    /// not is given the end-of-step kinematics, held.
    fn accepts_input_derivatives(&self) -> bool {
        true
    }

    /// Starts at `t0` with the tank at roll `kinematics`: the liquid at rest (in
    /// whatever sense the model has), the moment and the variables valid afterwards.
    fn initialize(&mut self, t0: f64, kinematics: [f64; 3]) -> Result<(), FluidError>;

    /// Advances from `t` (the model's time, [`Liquid::time`]) by `dt` under
    /// `kinematics` (measured from the step's start).
    fn advance(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError>;

    /// The model's time \[s\].
    fn time(&self) -> f64;

    /// The moment of the liquid on the tank about O, full depth, counter-clockwise
    /// positive \[N m\].
    fn moment(&self) -> f64;

    /// The time integral of the moment since initialisation \[N m s\], if the model
    /// keeps it; the adapter's step-mean moment needs it.
    fn impulse(&self) -> Option<f64> {
        None
    }

    /// The complete state.
    fn save(&self) -> Self::State;

    /// Restores a state saved by a model with the same settings.
    fn restore(&mut self, state: &Self::State) -> Result<(), FluidError>;
}

/// The version of the state envelope [`encode_state`] writes.
pub const STATE_FORMAT_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
struct Envelope<S> {
    format: u32,
    model: String,
    state: S,
}

/// Encodes a liquid's state with the model's name in the project's one binary encoding.
pub fn encode_state<S: Serialize>(model: &str, state: &S) -> Result<Vec<u8>, FluidError> {
    postcard::to_stdvec(&Envelope { format: STATE_FORMAT_VERSION, model: model.to_string(), state })
        .map_err(|e| FluidError::BadState(format!("encoding the {model} liquid's state: {e}")))
}

/// Decodes a state written by [`encode_state`] for `model`, refusing another format
/// version, another model, or bytes that are not such a state.
pub fn decode_state<S: DeserializeOwned>(model: &str, bytes: &[u8]) -> Result<S, FluidError> {
    let bad = |m: String| FluidError::BadState(format!("a saved {model} liquid state: {m}"));
    #[derive(Deserialize)]
    struct Head {
        format: u32,
        model: String,
    }
    let (head, _): (Head, _) = postcard::take_from_bytes(bytes).map_err(|e| bad(e.to_string()))?;
    if head.format != STATE_FORMAT_VERSION {
        return Err(bad(format!("format version {} (this build reads {STATE_FORMAT_VERSION})", head.format)));
    }
    if head.model != model {
        return Err(bad(format!("it is a state of the {} liquid", head.model)));
    }
    let env: Envelope<S> = postcard::from_bytes(bytes).map_err(|e| bad(e.to_string()))?;
    Ok(env.state)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_envelope_round_trips_bits_and_refuses_strangers() {
        let s = (vec![0.1f64, -0.0, f64::MIN_POSITIVE, 1e300], 7u64);
        let b = encode_state("toy", &s).unwrap();
        let back: (Vec<f64>, u64) = decode_state("toy", &b).unwrap();
        assert_eq!(back.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), s.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        assert_eq!(back.1, 7);
        let e = decode_state::<(Vec<f64>, u64)>("sph", &b).unwrap_err().to_string();
        assert!(e.contains("state of the toy liquid"), "{e}");
        assert!(decode_state::<(Vec<f64>, u64)>("toy", &b[..5]).is_err());
        assert!(decode_state::<(Vec<f64>, u64)>("toy", b"").is_err());
    }

    #[test]
    fn kinematics_ramp() {
        let k = RollKinematics { value: [0.1, 0.2, 0.3], slope: [1.0, 0.0, -1.0] };
        assert_eq!(k.at(0.0), [0.1, 0.2, 0.3]);
        assert_eq!(k.at(0.5), [0.6, 0.2, -0.2]);
        assert_eq!(RollKinematics::held([1.0, 2.0, 3.0]).at(9.0), [1.0, 2.0, 3.0]);
    }
}
