//! Figures from the library's results: an identification's validation, a diagnosis's
//! nominal and extended simulations of the held-out data and its findings.

use super::{Channel, Figure, Gain, Input, Line, Model};
use auv_ident::data::Experiment;
use auv_ident::diagnose::Diagnosis;
use auv_ident::identify::Identification;
use auv_ident::sim::Simulation;

/// Output `c` of `sim` at the times `t`: a model whose effect transformed the data
/// simulates extra samples; these are skipped by matching times (`NaN` where the
/// simulation has no sample).
fn at_times(t: &[f64], sim: &Simulation, c: usize) -> Vec<f64> {
    let y = sim.output(c);
    t.iter()
        .map(|&tq| {
            let k = sim.t.partition_point(|&s| s < tq - 1e-9);
            if k < sim.t.len() && (sim.t[k] - tq).abs() <= 1e-9 * (1.0 + tq.abs()) {
                y[k]
            } else {
                f64::NAN
            }
        })
        .collect()
}

fn note(data: &[Experiment], held_out: bool) -> String {
    let e = &data[0];
    let which = if held_out {
        "held-out data (not fitted)"
    } else {
        "training data (nothing was held out)"
    };
    let more = if data.len() > 1 {
        format!(", experiment 1 of {}", data.len())
    } else {
        String::new()
    };
    format!(
        "{which}: {}{more}, {} samples over {:.1} s; free-run simulation from the first sample",
        e.name,
        e.len(),
        e.duration_secs()
    )
}

fn inputs(e: &Experiment, names: &[String]) -> Vec<Input> {
    names
        .iter()
        .filter_map(|n| {
            e.channel(n).map(|v| Input {
                name: n.clone(),
                values: v.to_vec(),
            })
        })
        .collect()
}

/// The figure of `auv ident --plot`: the first validation experiment, measured against the
/// identified model's simulation, per output channel; the model's inputs.
pub fn identification(id: &Identification) -> Option<Figure> {
    let e = id.validation_data.first()?;
    let sim = id.validation.simulations.first()?;
    let channels = id
        .oe
        .output_names
        .iter()
        .enumerate()
        .filter_map(|(c, name)| {
            let m = e.channel(name)?;
            let fit = id
                .validation
                .channel(name)
                .map_or(f64::NAN, |v| v.fit_percent);
            Some(Channel {
                name: name.clone(),
                measured: m.to_vec(),
                simulated: vec![at_times(e.t(), sim, c)],
                fit_percent: vec![fit],
            })
        })
        .collect();
    Some(Figure {
        title: format!("auv ident: {} identified", id.oe.model),
        note: note(&id.validation_data, id.held_out),
        t: e.t().to_vec(),
        models: vec![Model {
            label: format!("{} (identified)", id.oe.model),
            line: Line::Solid,
        }],
        channels,
        inputs: inputs(e, &id.model.as_model().inputs()),
        gains: None,
    })
}

/// The figure of `auv diagnose --plot`: the first held-out experiment, measured against the
/// nominal and the extended model, per output channel; the inputs; each finding's gain.
pub fn diagnosis(d: &Diagnosis) -> Option<Figure> {
    let e = d.validation_data.first()?;
    let nom = d.nominal.held.sims.first()?;
    let ext = d.extended.held.sims.first()?;
    let model = d.nominal.chain.model();
    let fit = |fits: &[(String, f64)], name: &str| {
        fits.iter().find(|f| f.0 == name).map_or(f64::NAN, |f| f.1)
    };
    let channels = model
        .outputs()
        .iter()
        .enumerate()
        .filter_map(|(c, name)| {
            let m = e.channel(name)?;
            Some(Channel {
                name: name.clone(),
                measured: m.to_vec(),
                simulated: vec![at_times(e.t(), nom, c), at_times(e.t(), ext, c)],
                fit_percent: vec![
                    fit(&d.nominal.held.fit_percent, name),
                    fit(&d.extended.held.fit_percent, name),
                ],
            })
        })
        .collect();
    let effects = d.report.effects();
    let unexplained = d
        .report
        .symptoms
        .iter()
        .any(|s| s.contains("does not explain the data"));
    let title = if effects.is_empty() {
        format!(
            "auv diagnose: {}, no effect found ({})",
            d.report.model,
            if unexplained {
                "and the model does not explain the data"
            } else {
                "the nominal model explains the data"
            }
        )
    } else {
        format!(
            "auv diagnose: {} extended by {}",
            d.report.model,
            effects.join(" + ")
        )
    };
    let gains = d
        .report
        .findings
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let params: Vec<String> = f
                .params
                .0
                .iter()
                .take(3)
                .map(|(n, v)| format!("{n} = {v:.3}"))
                .collect();
            let more = if f.params.0.len() > 3 { ", ..." } else { "" };
            Gain {
                label: format!("{}. {} ({}{more})", i + 1, f.effect, params.join(", ")),
                per_channel: f.validation_fit_gain.0.clone(),
            }
        })
        .collect();
    Some(Figure {
        title,
        note: note(&d.validation_data, d.held_out),
        t: e.t().to_vec(),
        models: vec![
            Model {
                label: format!("nominal {}", d.report.model),
                line: Line::Dashed,
            },
            Model {
                label: "extended".into(),
                line: Line::Solid,
            },
        ],
        channels,
        inputs: inputs(e, &model.inputs()),
        gains: Some(gains),
    })
}
