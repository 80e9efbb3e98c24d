//! Vehicle logs (auv-log) to numpy: the converted table, its report, and the topics of a log.
// auv-log's errors carry their context as values and occur once per call, never in a loop: their
// size costs nothing measurable (the same allowance as in auv-log itself).
#![allow(clippy::result_large_err)]

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::log_err;

/// The map text to use: `map_text`, or auv's own MCAP map when it is `None`.
fn map_text(logs: &[auv_log::LogPath], map: Option<&str>) -> Result<String, auv_log::Error> {
    if let Some(m) = map {
        return Ok(m.to_string());
    }
    let mut infos = Vec::new();
    for lp in logs {
        infos.extend(auv_log::inspect(lp, true)?);
    }
    auv_log::auv_mcap_map(&infos).ok_or(auv_log::Error::Map {
        key: String::new(),
        span: None,
        detail: "this log needs a map (only the MCAP files `auv run` writes convert without one)"
            .into(),
        expected: Some("map=... (docs/logs.md)".into()),
    })
}

/// Converts the logs of one experiment with a map (TOML text; `None`: the map of auv's own
/// MCAP). Returns `(names, t, values[rows, names], t0_ns, report)`.
#[pyfunction]
#[pyo3(signature = (paths, map_text=None, rate_hz=None))]
#[allow(clippy::type_complexity)]
pub fn read_log<'py>(
    py: Python<'py>,
    paths: Vec<String>,
    map_text: Option<String>,
    rate_hz: Option<f64>,
) -> PyResult<(
    Vec<String>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    i64,
    Bound<'py, PyDict>,
)> {
    let logs: Vec<auv_log::LogPath> = paths.iter().map(|p| auv_log::LogPath::parse(p)).collect();
    let (table, src) = py
        .detach(|| {
            let src = self::map_text(&logs, map_text.as_deref())?;
            let map = auv_log::Map::parse(&src)?;
            let opts = auv_log::Options { rate_hz };
            auv_log::convert(&logs, &map, &src, &opts).map(|t| (t, src))
        })
        .map_err(|e| log_err(e, map_text.as_deref().unwrap_or("")))?;
    let _ = src;
    let rows = table.t_secs.len();
    let cols = table.names.len();
    let mut values = Array2::<f64>::zeros((rows, cols));
    for (c, col) in table.columns.iter().enumerate() {
        for (r, v) in col.iter().enumerate() {
            values[(r, c)] = *v;
        }
    }
    let report = PyDict::new(py);
    report.set_item("base", &table.report.base)?;
    let topics = pyo3::types::PyList::empty(py);
    for t in &table.report.topics {
        let d = PyDict::new(py);
        d.set_item("topic", &t.topic)?;
        d.set_item("messages", t.messages)?;
        d.set_item("stamps", &t.stamps)?;
        d.set_item("out_of_order", t.out_of_order)?;
        d.set_item("duplicates", t.duplicates)?;
        d.set_item("max_gap_secs", t.max_gap_secs)?;
        d.set_item("gaps", t.gaps)?;
        d.set_item("first_ns", t.span_ns.0)?;
        d.set_item("last_ns", t.span_ns.1)?;
        topics.append(d)?;
    }
    report.set_item("topics", topics)?;
    Ok((
        table.names,
        table.t_secs.into_pyarray(py),
        values.into_pyarray(py),
        table.t0_ns,
        report,
    ))
}

/// The topics of a log: `[(topic, type, encoding, count, first_ns, last_ns, [(field, type)])]`.
#[pyfunction]
#[pyo3(signature = (path, fields=false))]
#[allow(clippy::type_complexity)]
pub fn inspect_log(
    py: Python<'_>,
    path: String,
    fields: bool,
) -> PyResult<
    Vec<(
        String,
        String,
        String,
        u64,
        Option<i64>,
        Option<i64>,
        Vec<(String, String)>,
    )>,
> {
    let lp = auv_log::LogPath::parse(&path);
    let infos = py
        .detach(|| auv_log::inspect(&lp, fields))
        .map_err(|e| log_err(e, ""))?;
    Ok(infos
        .into_iter()
        .flat_map(|i| i.topics)
        .map(|t| {
            (
                t.topic,
                t.schema,
                t.encoding,
                t.count,
                t.span_ns.map(|s| s.0),
                t.span_ns.map(|s| s.1),
                t.fields,
            )
        })
        .collect())
}
