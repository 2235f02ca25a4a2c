//! How the temperature η of iteration i is chosen, for policy iteration and
//! for function approximation alike (paper §3.5): given, scheduled, or set by
//! a trust region on the step's size.

use crate::core::error::{check_range, Error};
use crate::core::ranges::{self, Real};
use serde::{Deserialize, Deserializer, Serialize};

/// How η is chosen at iteration i.
///
/// In JSON a trust region may leave out `decay` (1) and `epsilon_min` (ε):
/// `{"trust_region": {"epsilon": 0.1}}` is the constant region `D_α ≤ 0.1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Temperature {
    /// A fixed η.
    Fixed {
        /// η.
        eta: f64,
    },
    /// `η_i = max(η₀ aⁱ, η_min)`, with `η_min` the smallest accepted η₀ (a = 1: fixed η).
    Schedule {
        /// η₀.
        eta0: f64,
        /// a.
        decay: f64,
    },
    /// `D_α(ρ‖ρ₀) ≤ ε_i = max(ε aⁱ, ε_min)`, η optimised.
    #[serde(deserialize_with = "trust_region_fields")]
    TrustRegion {
        /// ε of iteration 0.
        epsilon: f64,
        /// ε's factor per iteration, a.
        decay: f64,
        /// The floor ε_min of the decayed ε.
        epsilon_min: f64,
    },
}

/// Each variant's JSON tag and fields, for readers that look up the fields
/// they know and so never see an unknown one (the wasm boundary checks a
/// settings object's keys against these).
pub const VARIANT_FIELDS: [(&str, &[&str]); 3] = [
    ("fixed", &["eta"]),
    ("schedule", &["eta0", "decay"]),
    ("trust_region", &["epsilon", "decay", "epsilon_min"]),
];

/// What a [`Temperature`] asks of iteration i's solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Solve at this η.
    Eta(f64),
    /// Find the η whose step has `D_α = ε`, this ε.
    TrustRegion(f64),
}

impl Temperature {
    /// The constant trust region `D_α ≤ ε` (no decay).
    pub fn trust_region(epsilon: f64) -> Temperature {
        Temperature::TrustRegion {
            epsilon,
            decay: 1.0,
            epsilon_min: epsilon,
        }
    }

    /// Whether η is searched for (a trust region) rather than given.
    pub fn is_trust_region(&self) -> bool {
        matches!(self, Temperature::TrustRegion { .. })
    }

    /// Checks η and η₀ against [`ranges::ETA`] and [`ranges::ETA0`], the decay
    /// against [`ranges::DECAY`], ε against `epsilon` (the experiment's range)
    /// and `ε_min` against `[epsilon.min, ε]`.
    ///
    /// # Errors
    /// [`Error::Parameter`] naming the first value out of range.
    pub fn check(&self, epsilon: Real) -> Result<(), Error> {
        match *self {
            Temperature::Fixed { eta } => {
                ranges::ETA.check(eta)?;
            }
            Temperature::Schedule { eta0, decay } => {
                ranges::ETA0.check(eta0)?;
                ranges::DECAY.check(decay)?;
            }
            Temperature::TrustRegion {
                epsilon: e,
                decay,
                epsilon_min,
            } => {
                epsilon.check(e)?;
                ranges::DECAY.check(decay)?;
                check_range(
                    "epsilon_min",
                    epsilon_min,
                    epsilon.min,
                    e,
                    "finite, in [the smallest epsilon, epsilon]",
                )?;
            }
        }
        Ok(())
    }

    /// What iteration `i` solves for.
    pub fn at(&self, i: usize) -> Step {
        let i = i as i32;
        match *self {
            Temperature::Fixed { eta } => Step::Eta(eta),
            Temperature::Schedule { eta0, decay } => {
                Step::Eta((eta0 * decay.powi(i)).max(ranges::ETA0.min))
            }
            Temperature::TrustRegion {
                epsilon,
                decay,
                epsilon_min,
            } => Step::TrustRegion((epsilon * decay.powi(i)).max(epsilon_min)),
        }
    }
}

/// A trust region's fields from JSON, where `decay` (1) and `epsilon_min` (ε)
/// may be left out.
fn trust_region_fields<'de, D: Deserializer<'de>>(d: D) -> Result<(f64, f64, f64), D::Error> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Region {
        epsilon: f64,
        decay: Option<f64>,
        epsilon_min: Option<f64>,
    }
    let r = Region::deserialize(d)?;
    Ok((
        r.epsilon,
        r.decay.unwrap_or(1.0),
        r.epsilon_min.unwrap_or(r.epsilon),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trust_region_without_decay_is_constant() {
        let t: Temperature = serde_json::from_str(r#"{"trust_region": {"epsilon": 0.1}}"#).unwrap();
        assert_eq!(t, Temperature::trust_region(0.1));
        assert_eq!(t.at(7), Step::TrustRegion(0.1));
    }

    #[test]
    fn a_schedule_decays_to_its_floor() {
        let t = Temperature::Schedule {
            eta0: 1.0,
            decay: 0.5,
        };
        assert_eq!(t.at(2), Step::Eta(0.25));
        assert_eq!(t.at(100), Step::Eta(ranges::ETA0.min));
    }

    #[test]
    fn the_variant_fields_are_the_ones_json_accepts() {
        for (tag, fields) in VARIANT_FIELDS {
            let body: Vec<String> = fields.iter().map(|f| format!("\"{f}\": 0.5")).collect();
            let all = format!("{{\"{tag}\": {{{}}}}}", body.join(", "));
            assert!(serde_json::from_str::<Temperature>(&all).is_ok(), "{all}");
            // The listed fields are accepted, and no other.
            let extra = format!("{{\"{tag}\": {{{}, \"other\": 1}}}}", body.join(", "));
            assert!(
                serde_json::from_str::<Temperature>(&extra).is_err(),
                "{extra}"
            );
        }
    }

    #[test]
    fn unknown_fields_and_a_floor_above_epsilon_are_refused() {
        let typo = r#"{"schedule": {"eta0": 1, "decay": 1, "typo": 1}}"#;
        assert!(serde_json::from_str::<Temperature>(typo).is_err());
        let typo = r#"{"trust_region": {"epsilon": 0.1, "typo": 1}}"#;
        assert!(serde_json::from_str::<Temperature>(typo).is_err());
        let t = Temperature::TrustRegion {
            epsilon: 0.1,
            decay: 1.0,
            epsilon_min: 0.2,
        };
        assert!(matches!(
            t.check(ranges::EPSILON),
            Err(Error::Parameter {
                name: "epsilon_min",
                ..
            })
        ));
    }
}
