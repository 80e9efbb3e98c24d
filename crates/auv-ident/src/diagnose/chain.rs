//! The current model of a diagnosis: the nominal model and the accepted extensions, in
//! order.
//!
//! An extension either wraps the model ([`Effect::extend`]) or, on a 6-DOF vehicle file,
//! frees parameters in the vehicle's own equations ([`Effect::vehicle_params`]). The vehicle
//! parameters live inside the nominal model, so a chain with vehicle-level effects is
//! rebuilt from the vehicle file: the nominal model with every accepted vehicle parameter
//! free, then every wrapping extension again, in order. Parameters are matched by name
//! between chains (the names are unique: vehicle paths, effect parameters named after
//! their actuator), so a fit of one chain starts the next.

use super::effect::{Context, Effect, Label, VehicleParamSpec};
use super::nominal;
use super::wrap::DynModel;
use crate::data::Experiment;
use crate::error::{Error, Result};
use crate::models::{NamedModel, VehicleFile};
use std::sync::Arc;

/// One accepted extension.
#[derive(Clone)]
struct Layer {
    effect: Arc<dyn Effect>,
    actuator: Option<String>,
    /// The names of the effect's own parameters.
    own: Vec<String>,
    /// Whether its first parameter is profiled (acts on the data).
    profiled: bool,
    /// Whether its parameters are held at a model-free estimate ([`Effect::held`]).
    held: bool,
    /// Vehicle parameters freed by a vehicle-level effect (empty for a wrapper).
    vehicle: Vec<VehicleParamSpec>,
}

/// The nominal model and the accepted extensions.
#[derive(Clone)]
pub struct Chain {
    nominal: DynModel,
    /// The nominal vehicle file of a 6-DOF diagnosis (the user's free parameters only).
    base_vehicle: Option<VehicleFile>,
    /// The vehicle file with every accepted vehicle parameter free.
    vehicle: Option<VehicleFile>,
    layers: Vec<Layer>,
    model: DynModel,
}

impl Chain {
    /// The nominal model alone (`vehicle`: its vehicle file, for a 6-DOF diagnosis).
    pub fn new(nominal: DynModel, vehicle: Option<VehicleFile>) -> Self {
        Self {
            model: nominal.clone(),
            nominal,
            vehicle: vehicle.clone(),
            base_vehicle: vehicle,
            layers: Vec::new(),
        }
    }

    /// The outermost model.
    pub fn model(&self) -> &DynModel {
        &self.model
    }

    /// The nominal model (without any extension).
    pub fn nominal(&self) -> &DynModel {
        &self.nominal
    }

    /// The vehicle file with the accepted vehicle parameters free (6-DOF diagnosis).
    pub fn vehicle(&self) -> Option<&VehicleFile> {
        self.vehicle.as_ref()
    }

    /// The accepted effects, in order (the nominal model's command timing is not one).
    pub fn labels(&self) -> Vec<Label> {
        self.layers
            .iter()
            .filter(|l| l.effect.name() != super::timing::NAME)
            .map(|l| Label::new(l.effect.name(), l.actuator.as_deref()))
            .collect()
    }

    /// The accepted effects whose parameters the model fits (not the measured ones, not the
    /// command timing): those a later effect can make redundant.
    pub fn fitted_labels(&self) -> Vec<Label> {
        self.layers
            .iter()
            .filter(|l| !l.held && l.effect.name() != super::timing::NAME)
            .map(|l| Label::new(l.effect.name(), l.actuator.as_deref()))
            .collect()
    }

    /// The accepted effects with a profiled parameter (not the command timing): `(label,
    /// the parameter's name, the effect)`.
    pub fn profiled_effects(&self) -> Vec<(Label, String, Arc<dyn Effect>)> {
        self.layers
            .iter()
            .filter(|l| l.profiled && !l.held && l.effect.name() != super::timing::NAME)
            .map(|l| {
                (
                    Label::new(l.effect.name(), l.actuator.as_deref()),
                    l.own[0].clone(),
                    l.effect.clone(),
                )
            })
            .collect()
    }

    /// True when an accepted effect's parameters are held at a model-free measurement.
    pub fn has_measured(&self) -> bool {
        self.layers.iter().any(|l| l.held)
    }

    /// The names of the own parameters of the accepted effect `label`.
    pub fn own_of(&self, label: &Label) -> Vec<String> {
        self.layers
            .iter()
            .filter(|l| Label::new(l.effect.name(), l.actuator.as_deref()) == *label)
            .flat_map(|l| l.own.clone())
            .collect()
    }

    /// The chain without the accepted effect `label`: the nominal model extended by every
    /// other layer again, in order (`ctx`: the stage's context, for the effects' extension).
    pub fn without(&self, label: &Label, ctx: &Context) -> Result<Chain> {
        let nominal = match &self.base_vehicle {
            Some(v) => nominal::dyn_model(NamedModel::Vehicle(Box::new(v.clone()))),
            None => self.nominal.clone(),
        };
        let mut chain = Chain::new(nominal, self.base_vehicle.clone());
        for l in &self.layers {
            if Label::new(l.effect.name(), l.actuator.as_deref()) == *label {
                continue;
            }
            let next = {
                let c = Context {
                    model: chain.model(),
                    vehicle: chain.vehicle(),
                    ..ctx.on(l.actuator.as_deref())
                };
                chain.extended(&l.effect, &c)?
            };
            chain = next;
        }
        Ok(chain)
    }

    /// The chain with its command timing ([`super::timing::CommandTiming`]) replaced by
    /// `timing` (the model is the same: the timing acts on the data).
    pub fn with_timing(&self, timing: Arc<dyn Effect>) -> Chain {
        let mut chain = self.clone();
        for l in &mut chain.layers {
            if l.effect.name() == super::timing::NAME {
                l.effect = timing.clone();
            }
        }
        chain
    }

    /// The names of the last extension's own parameters.
    pub fn last_own(&self) -> &[String] {
        self.layers.last().map_or(&[], |l| l.own.as_slice())
    }

    /// Parameters held fixed by output error: the profiled ones and those held at a
    /// model-free estimate. Each is an estimated unknown of the BIC.
    pub fn fixed(&self) -> Vec<String> {
        self.layers
            .iter()
            .flat_map(|l| match (l.held, l.profiled) {
                (true, _) => l.own.clone(),
                (false, true) => vec![l.own[0].clone()],
                (false, false) => Vec::new(),
            })
            .collect()
    }

    /// The data as the outermost model sees it, from the original experiments, at the
    /// parameters `params` (model order).
    pub fn transform(&self, exps: &[Experiment], params: &[f64]) -> Result<Vec<Experiment>> {
        let names: Vec<String> = self.model.params().into_iter().map(|p| p.name).collect();
        let mut out = exps.to_vec();
        for l in self.layers.iter().filter(|l| l.profiled) {
            let own = l
                .own
                .iter()
                .map(|n| {
                    names
                        .iter()
                        .position(|m| m == n)
                        .map(|j| params[j])
                        .ok_or_else(|| Error::UnknownParameter {
                            model: self.model.name(),
                            name: n.clone(),
                        })
                })
                .collect::<Result<Vec<f64>>>()?;
            out = out
                .iter()
                .map(|e| {
                    l.effect
                        .transform(&*self.model, e, &own, l.actuator.as_deref())
                })
                .collect::<Result<_>>()?;
        }
        Ok(out)
    }

    /// The chain extended by `effect` (on `ctx.actuator`): wrapped, or rebuilt with the
    /// effect's vehicle parameters free in the nominal vehicle.
    pub fn extended(&self, effect: &Arc<dyn Effect>, ctx: &Context) -> Result<Chain> {
        let before: Vec<String> = self.model.params().into_iter().map(|p| p.name).collect();
        let vehicle_params = match &self.base_vehicle {
            Some(_) => effect.vehicle_params(ctx).filter(|v| !v.is_empty()),
            None => None,
        };
        let mut next = self.clone();
        let profiled = effect.profile(ctx).is_some();
        let held = effect.held(ctx).is_some();
        match vehicle_params {
            Some(specs) => {
                next.layers.push(Layer {
                    effect: effect.clone(),
                    actuator: ctx.actuator.map(str::to_string),
                    own: specs.iter().map(|s| s.spec.name.clone()).collect(),
                    profiled,
                    held,
                    vehicle: specs,
                });
                next.rebuild(ctx)?;
            }
            None => {
                let model = effect.extend(self.model.clone(), ctx)?;
                let own = model
                    .params()
                    .into_iter()
                    .map(|p| p.name)
                    .filter(|n| !before.contains(n))
                    .collect();
                next.layers.push(Layer {
                    effect: effect.clone(),
                    actuator: ctx.actuator.map(str::to_string),
                    own,
                    profiled,
                    held,
                    vehicle: Vec::new(),
                });
                next.model = model;
            }
        }
        Ok(next)
    }

    /// Rebuilds the nominal vehicle with every layer's vehicle parameters free, then the
    /// wrapping layers over it.
    fn rebuild(&mut self, ctx: &Context) -> Result<()> {
        let Some(base) = &self.base_vehicle else {
            return Ok(());
        };
        let extra: Vec<(String, crate::model::ParamSpec)> = self
            .layers
            .iter()
            .flat_map(|l| l.vehicle.iter().map(|s| (s.path.clone(), s.spec.clone())))
            .collect();
        let vehicle = base.with_extra(&extra)?;
        let mut model = nominal::dyn_model(NamedModel::Vehicle(Box::new(vehicle.clone())));
        self.nominal = model.clone();
        for l in self.layers.iter().filter(|l| l.vehicle.is_empty()) {
            let c = Context {
                model: &model,
                vehicle: Some(&vehicle),
                ..ctx.on(l.actuator.as_deref())
            };
            model = l.effect.extend(model.clone(), &c)?;
        }
        self.vehicle = Some(vehicle);
        self.model = model;
        Ok(())
    }
}

/// `values` (named) placed into the parameter order of `specs`: by name where known, else
/// the spec's start value.
pub fn by_name(specs: &[crate::model::ParamSpec], names: &[String], values: &[f64]) -> Vec<f64> {
    specs
        .iter()
        .map(|s| {
            names
                .iter()
                .position(|n| *n == s.name)
                .map_or(s.value, |j| values[j])
        })
        .collect()
}
