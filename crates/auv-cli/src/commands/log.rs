//! `auv log inspect FILE...` lists a log's topics (types, counts, rates, spans; `--fields`
//! the numeric fields of each message definition); `auv log convert FILE... --map MAP.toml
//! -o data.csv` writes the FORMATS.md CSV (docs/logs.md). The files of one `convert` are one
//! experiment (e.g. a navigation export and a wrench export of the same run). `auv ident` and
//! `auv diagnose` read logs the same way with `--map` ([`experiments`]).

use crate::diag::{CliError, CliResult, Diagnostic, Doc, Location, did_you_mean, list};
use crate::load::{Source, read_source};
use crate::output::atomic::AtomicFile;
use crate::output::csv::CsvSink;
use auv_ident::data::Experiment;
use auv_log::{Error as LogError, LogPath, Map, Options, Table};
use std::io::Write;
use std::path::{Path, PathBuf};

/// One-line help.
pub const ABOUT: &str =
    "Vehicle logs (ROS 2 MCAP, ROS 1 bags, topic CSVs): list topics, convert to the data CSV";

/// Arguments of `auv log`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: LogCommand,
}

#[derive(clap::Subcommand)]
enum LogCommand {
    /// List topics: message type, count, rate and time span.
    Inspect(InspectArgs),
    /// Convert logs to the FORMATS.md CSV with a map file (docs/logs.md).
    Convert(ConvertArgs),
}

#[derive(clap::Args)]
struct InspectArgs {
    /// Log files (MCAP, ROS 1 .bag, CSV; a ROS 2 bag directory); `TOPIC=FILE.csv` names a
    /// CSV's topic.
    #[arg(required = true)]
    files: Vec<String>,
    /// Also list every numeric field of each topic's message definition (the paths a map
    /// names).
    #[arg(long)]
    fields: bool,
}

#[derive(clap::Args)]
struct ConvertArgs {
    /// The logs of one run (MCAP, ROS 1 .bag, CSV, a ROS 2 bag directory); `TOPIC=FILE.csv`
    /// names a CSV's topic (default: its file name without `.csv`).
    #[arg(required = true)]
    files: Vec<String>,
    /// The map file (TOML, docs/logs.md). Optional for the MCAP files `auv run` writes.
    #[arg(long)]
    map: Option<PathBuf>,
    /// The CSV to write (`-`: standard output).
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
    /// Rows at this rate (Hz) instead of the map's time base.
    #[arg(long)]
    rate: Option<f64>,
}

/// Runs `auv log`.
pub fn execute(args: Args) -> CliResult {
    match args.command {
        LogCommand::Inspect(a) => inspect(a),
        LogCommand::Convert(a) => convert_cmd(a),
    }
}

fn fmt_time(ns: i64) -> String {
    format!("{:.3}", ns as f64 / 1e9)
}

fn inspect(a: InspectArgs) -> CliResult {
    for arg in &a.files {
        let lp = LogPath::parse(arg);
        let infos = auv_log::inspect(&lp, a.fields).map_err(|e| log_error(e, None))?;
        for info in infos {
            let n: u64 = info.topics.iter().map(|t| t.count).sum();
            println!(
                "{} ({}): {} topics, {} messages",
                info.path.display(),
                info.format.name(),
                info.topics.len(),
                n
            );
            let w = info
                .topics
                .iter()
                .map(|t| t.topic.len())
                .max()
                .unwrap_or(5)
                .max(5);
            let ws = info
                .topics
                .iter()
                .map(|t| t.schema.len())
                .max()
                .unwrap_or(4)
                .max(4);
            println!(
                "  {:<w$}  {:<ws$}  {:>8}  {:>10}  {:>9}  {:>22}  {:>22}",
                "topic", "type", "encoding", "messages", "rate Hz", "first (s since epoch)", "last"
            );
            for t in &info.topics {
                let (rate, first, last) = match t.span_ns {
                    Some((a, b)) => (
                        if b > a && t.count > 1 {
                            format!("{:.2}", (t.count - 1) as f64 / ((b - a) as f64 / 1e9))
                        } else {
                            "-".into()
                        },
                        fmt_time(a),
                        fmt_time(b),
                    ),
                    None => ("-".into(), "-".into(), "-".into()),
                };
                println!(
                    "  {:<w$}  {:<ws$}  {:>8}  {:>10}  {:>9}  {:>22}  {:>22}",
                    t.topic, t.schema, t.encoding, t.count, rate, first, last
                );
                if a.fields {
                    for (p, ty) in &t.fields {
                        println!("      {p}  ({ty})");
                    }
                }
            }
        }
    }
    Ok(())
}

/// Reads a map file.
fn read_map(path: &Path) -> CliResult<(Map, Source)> {
    let src = read_source(path)?;
    let map = Map::parse(&src.text).map_err(|e| log_error(e, Some(&src)))?;
    Ok((map, src))
}

/// Converts one experiment's logs, as `auv log convert` does: with the map file, or without
/// one with auv's own MCAP map; every error rendered as the command reports it.
pub fn convert(logs: &[LogPath], map: Option<&Path>, rate: Option<f64>) -> CliResult<Table> {
    let opts = Options { rate_hz: rate };
    if let Some(r) = rate
        && !(r > 0.0 && r.is_finite())
    {
        return Err(Diagnostic::new("--rate", format!("rate {r} is not positive"))
            .expected("a rate in Hz > 0")
            .into());
    }
    let (map, src) = match map {
        Some(p) => read_map(p)?,
        None => {
            let mut infos = Vec::new();
            for lp in logs {
                infos.extend(auv_log::inspect(lp, true).map_err(|e| log_error(e, None))?);
            }
            let Some(text) = auv_log::auv_mcap_map(&infos) else {
                let first = logs.first().map_or(PathBuf::new(), |l| l.path.clone());
                return Err(Diagnostic::new(first, "this log needs a map file")
                    .expected("`--map MAP.toml` (docs/logs.md): which topic and field gives each column")
                    .help("`auv log inspect --fields FILE` lists the topics and fields a map can name")
                    .into());
            };
            let src = Source {
                path: PathBuf::from("<map of auv's own MCAP>"),
                text,
            };
            let map = Map::parse(&src.text).map_err(|e| log_error(e, Some(&src)))?;
            (map, src)
        }
    };
    auv_log::convert(logs, &map, &src.text, &opts).map_err(|e| log_error(e, Some(&src)))
}

/// The experiments of `auv ident`/`auv diagnose` from logs: each argument is one
/// experiment, its files joined by commas (`nav.csv,wrench.csv`).
pub fn experiments(args: &[PathBuf], map: &Path) -> CliResult<Vec<Experiment>> {
    let mut out = Vec::new();
    for a in args {
        let s = a.to_string_lossy();
        let logs: Vec<LogPath> = s.split(',').map(LogPath::parse).collect();
        let table = convert(&logs, Some(map), None)?;
        print_report(&table, &mut std::io::stdout());
        let name = logs
            .first()
            .and_then(|l| l.path.file_name())
            .and_then(|n| n.to_str())
            .unwrap_or("log")
            .to_string();
        out.push(experiment(name, &table, a)?);
    }
    Ok(out)
}

fn experiment(name: String, t: &Table, file: &Path) -> CliResult<Experiment> {
    let bad = |e: auv_ident::Error| Diagnostic::new(file, e.to_string());
    let mut e = Experiment::new(name, t.t_secs.clone()).map_err(bad)?;
    for (n, c) in t.names.iter().zip(&t.columns) {
        e.insert(n.clone(), c.clone()).map_err(bad)?;
    }
    Ok(e)
}

fn print_report(t: &Table, out: &mut dyn Write) {
    let r = &t.report;
    let _ = writeln!(
        out,
        "{} rows, time base: {}, t = 0 at {} s since the epoch",
        t.t_secs.len(),
        r.base,
        fmt_time(t.t0_ns)
    );
    for tr in &r.topics {
        let mut notes = Vec::new();
        if tr.out_of_order > 0 {
            notes.push(format!("{} out of order (sorted)", tr.out_of_order));
        }
        if tr.duplicates > 0 {
            notes.push(format!("{} duplicate stamps (the last kept)", tr.duplicates));
        }
        if tr.gaps > 0 {
            notes.push(format!(
                "{} gaps longer than {:.3} s (left empty)",
                tr.gaps, tr.max_gap_secs
            ));
        }
        let _ = writeln!(
            out,
            "  {}: {} messages, {}{}",
            tr.topic,
            tr.messages,
            tr.stamps,
            if notes.is_empty() {
                String::new()
            } else {
                format!("; {}", notes.join(", "))
            }
        );
    }
    let _ = writeln!(out, "  columns: t {}", t.names.join(" "));
}

fn convert_cmd(a: ConvertArgs) -> CliResult {
    let logs: Vec<LogPath> = a.files.iter().map(|f| LogPath::parse(f)).collect();
    let table = convert(&logs, a.map.as_deref(), a.rate)?;
    let mut names = vec!["t".to_string()];
    names.extend(table.names.iter().cloned());
    let write_rows = |w: &mut dyn Write| -> std::io::Result<()> {
        let mut sink = CsvSink::new(w, &names)?;
        let mut row = vec![0.0; names.len()];
        for k in 0..table.t_secs.len() {
            row[0] = table.t_secs[k];
            for (c, col) in table.columns.iter().enumerate() {
                row[c + 1] = col[k];
            }
            sink.row(&row)?;
        }
        sink.finish()?;
        Ok(())
    };
    if a.output.as_os_str() == "-" {
        let stdout = std::io::stdout();
        let mut lock = stdout.lock();
        write_rows(&mut lock)?;
        print_report(&table, &mut std::io::stderr());
    } else {
        let mut f = AtomicFile::create(&a.output)?;
        {
            let mut w = std::io::BufWriter::new(f.file());
            write_rows(&mut w)?;
            w.flush()?;
        }
        f.commit()?;
        print_report(&table, &mut std::io::stdout());
        println!("written to {}", a.output.display());
    }
    Ok(())
}

/// A log error as the CLI shows it: map errors at their line and column in the map, file
/// errors naming the file; exit 2 for bad input, 1 for I/O.
pub fn log_error(e: LogError, map: Option<&Source>) -> CliError {
    if !e.is_input() {
        return CliError::Other(anyhow::anyhow!("{e}"));
    }
    let at = |d: Diagnostic, span: &Option<std::ops::Range<usize>>| -> Diagnostic {
        match (map, span) {
            (Some(src), Some(s)) => d.at(Location::of_span(&src.text, s.clone())),
            _ => d,
        }
    };
    let map_path = map.map_or(PathBuf::from("map"), |m| m.path.clone());
    let d = match e {
        LogError::MapToml(t) => match map {
            Some(src) => Doc::new(&src.path, &src.text).toml_error(&t),
            None => Diagnostic::new(&map_path, t.message().to_string()),
        },
        LogError::Map {
            key,
            span,
            detail,
            expected,
        } => {
            let mut d = at(Diagnostic::new(&map_path, detail), &span);
            if !key.is_empty() {
                d = d.field(key);
            }
            if let Some(x) = expected {
                d = d.expected(x);
            }
            d
        }
        LogError::MissingTopic {
            key,
            span,
            topic,
            known,
        } => {
            let mut d = at(
                Diagnostic::new(&map_path, format!("no log has topic `{topic}`")),
                &span,
            )
            .field(key);
            let k: Vec<&str> = known.iter().map(String::as_str).collect();
            if !k.is_empty() {
                d = d.expected(format!("one of the logs' topics: {}", list(&k)));
            }
            if let Some(s) = did_you_mean(&topic, k.iter().copied()) {
                d = d.help(format!("did you mean `{s}`?"));
            }
            d
        }
        LogError::MissingField {
            key,
            span,
            topic,
            schema,
            field,
            detail,
            known,
        } => {
            let mut d = at(
                Diagnostic::new(&map_path, format!("topic `{topic}` ({schema}) {detail}")),
                &span,
            )
            .field(key);
            let k: Vec<&str> = known.iter().map(String::as_str).collect();
            if !k.is_empty() {
                d = d.expected(format!("one of {}", list(&k)));
                // The segment of the path that is not among the fields there.
                let hint = field
                    .split('.')
                    .map(|seg| seg.split('[').next().unwrap_or(seg))
                    .filter(|seg| !k.contains(seg))
                    .find_map(|seg| did_you_mean(seg, k.iter().copied()));
                if let Some(s) = hint {
                    d = d.help(format!("did you mean `{s}`?"));
                }
            }
            d
        }
        LogError::NoMessages { .. } | LogError::NoOverlap { .. } | LogError::BadTimeBase { .. } => {
            Diagnostic::new(&map_path, e.to_string())
        }
        other => {
            let file = match &other {
                LogError::NoSuchFile { file }
                | LogError::UnknownFormat { file, .. }
                | LogError::Corrupt { file, .. }
                | LogError::BadMessage { file, .. }
                | LogError::BadSchema { file, .. }
                | LogError::UnsupportedEncoding { file, .. }
                | LogError::BadCsv { file, .. }
                | LogError::Io { file, .. } => file.clone(),
                _ => PathBuf::new(),
            };
            let msg = match &other {
                LogError::BadCsv { line, detail, .. } => format!("line {line}: {detail}"),
                _ => {
                    let msg = other.to_string();
                    let prefix = format!("{}: ", file.display());
                    msg.strip_prefix(&prefix).unwrap_or(&msg).to_string()
                }
            };
            let mut d = Diagnostic::new(file, msg);
            if let LogError::UnsupportedEncoding { .. } = other {
                d = d.expected("ros2msg schemas with cdr messages, ros1msg with ros1, or json");
            }
            d
        }
    };
    d.into()
}
