//! [`LiquidSpec`]: a liquid of the tank as data, complete enough to build the same
//! component anywhere.
//!
//! The program turns a case file's `fluid` section into a spec and builds its fluid
//! component from it ([`LiquidSpec::build`]); `slosh fmu export --slot fluid` writes the
//! same spec into the liquid FMU's `resources/`, and the FMU's library builds its
//! component from it through the same function. So the native run and the FMU start
//! from the same numbers and the same code, whatever the liquid model.
//!
//! On disk a spec is the project's binary state envelope ([`crate::encode_state`]:
//! versioned, named, `postcard` inside, every `f64` as its eight bytes), so a value
//! survives the trip to the bit; [`LiquidSpec::to_json`] gives a readable copy.

use serde::{Deserialize, Serialize};
use slosh_coupler::{Component, ComponentError};

use crate::error::FluidError;
use crate::liquid::{decode_state, encode_state};
use crate::linear_sloshing::LinearSloshingParams;
use crate::{LinearSloshingLiquid, LiquidComponent, RigidLiquid, RigidLiquidParams, ShallowWaterLiquid, ShallowWaterParams, Snapshots, SphConfig, SphLiquid};

/// The name [`LiquidSpec::encode`] writes into its envelope.
const SPEC_NAME: &str = "liquid_spec";

/// One liquid model with all its settings, as the case file resolves them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LiquidSpec {
    /// The SPH tank (2D or 3D).
    Sph {
        /// The solver's configuration, `phi_fill` (the roll angle of the level fill) included.
        config: SphConfig,
        /// 2 or 3.
        dimension: u8,
        /// 3D only: how far above the fill the walls reach \[m\] (`None`: the whole tank).
        wall_reach: Option<f64>,
        /// Solver threads.
        threads: usize,
        /// Settling time before the start \[s\].
        settling_time: f64,
        /// `Q_fluid` is the mean over the coupling step (else the moment at the point).
        step_mean_moment: bool,
    },
    /// The linear modal liquid.
    LinearSloshing(LinearSloshingParams),
    /// The nonlinear shallow-water liquid.
    ShallowWater(ShallowWaterParams),
    /// The frozen (rigid) liquid.
    RigidLiquid(RigidLiquidParams),
}

impl LiquidSpec {
    /// The model's name as in the case file (`"sph"`, `"linear_sloshing"`, ...).
    pub fn model_name(&self) -> &'static str {
        match self {
            LiquidSpec::Sph { .. } => "sph",
            LiquidSpec::LinearSloshing(_) => "linear_sloshing",
            LiquidSpec::ShallowWater(_) => "shallow_water",
            LiquidSpec::RigidLiquid(_) => "rigid_liquid",
        }
    }

    /// Builds the component named `name` starting at `start_time` (SPH: its kinematics
    /// held at the fill angle from then on until the first step), with particle
    /// snapshots if given (SPH only).
    pub fn build(&self, name: &str, start_time: f64, snapshots: Option<Snapshots>) -> Result<Box<dyn Component>, ComponentError> {
        let fail = |e: FluidError| ComponentError::Failed { component: name.to_string(), message: e.to_string() };
        Ok(match self {
            LiquidSpec::Sph { config, dimension, wall_reach, threads, settling_time, step_mean_moment } => {
                let kin = crate::Kinematics::held(start_time, config.phi_fill, 0.0, 0.0);
                match dimension {
                    2 => {
                        let solver = config.build(kin).map_err(fail)?;
                        let liquid = SphLiquid::new(solver, *threads, *settling_time, snapshots).map_err(fail)?;
                        Box::new(LiquidComponent::new(name, liquid).with_step_mean_moment(*step_mean_moment)?)
                    }
                    3 => {
                        let solver = config.build_3d(kin, *wall_reach).map_err(fail)?;
                        let liquid = SphLiquid::new(solver, *threads, *settling_time, snapshots).map_err(fail)?;
                        Box::new(LiquidComponent::new(name, liquid).with_step_mean_moment(*step_mean_moment)?)
                    }
                    d => return Err(fail(FluidError::BadDimension(*d))),
                }
            }
            LiquidSpec::LinearSloshing(p) => Box::new(LiquidComponent::new(name, LinearSloshingLiquid::new(*p).map_err(fail)?)),
            LiquidSpec::ShallowWater(p) => Box::new(LiquidComponent::new(name, ShallowWaterLiquid::new(*p).map_err(fail)?)),
            LiquidSpec::RigidLiquid(p) => Box::new(LiquidComponent::new(name, RigidLiquid::new(*p).map_err(fail)?)),
        })
    }

    /// The spec as bytes (the FMU's `resources/liquid.spec`).
    pub fn encode(&self) -> Result<Vec<u8>, FluidError> {
        encode_state(SPEC_NAME, self)
    }

    /// A spec from bytes written by [`LiquidSpec::encode`].
    pub fn decode(bytes: &[u8]) -> Result<Self, FluidError> {
        decode_state(SPEC_NAME, bytes)
    }

    /// A readable copy (the FMU's `resources/liquid.json`; for people, not read back).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kind round trips through bytes to the bit, and builds.
    #[test]
    fn specs_round_trip_and_build() {
        let specs = [
            LiquidSpec::Sph { config: SphConfig { dx: 0.092 / 8.0, phi_fill: 0.1, ..SphConfig::default() }, dimension: 2, wall_reach: None, threads: 1, settling_time: 0.0, step_mean_moment: true },
            LiquidSpec::LinearSloshing(LinearSloshingParams { damping: crate::linear_sloshing::ModalDamping::Ratio { zeta: 0.01 }, ..LinearSloshingParams::default() }),
            LiquidSpec::RigidLiquid(RigidLiquidParams { added_inertia: 1.5, mass: 2.0, com_x: 0.0, com_y: -0.4, g: 9.81 }),
        ];
        for s in specs {
            let b = s.encode().unwrap();
            assert_eq!(LiquidSpec::decode(&b).unwrap(), s);
            let c = s.build("fluid", 0.0, None).unwrap();
            assert_eq!(c.value_ref("Q_fluid").unwrap(), 3);
            assert!(s.to_json().contains(s.model_name()) || matches!(s, LiquidSpec::Sph { .. }));
        }
        assert!(LiquidSpec::decode(b"junk").is_err());
    }
}
