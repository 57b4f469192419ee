//! A sweep's files: JSON lines (one [`SweepRecord`] per line, the format shards merge from),
//! CSV, and an SVG plot of the achieved value against the target with the cost of transport
//! along it; and the merge of shards.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use biped_sim::output::write_atomic;
use biped_sim::params::Criterion;
use plotters::prelude::*;

use super::sweep::{report_span, Shard, SweepRecord};

/// A failure to read, write or merge sweep files.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// File-system error.
    #[error("{}: {source}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A line that is not a sweep record.
    #[error("{}, line {line}: not a sweep record: {message}", path.display())]
    Parse {
        /// File.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The JSON parser's message.
        message: String,
    },
    /// Drawing error.
    #[error("cannot draw {}: {message}", path.display())]
    Plot {
        /// File.
        path: PathBuf,
        /// Cause.
        message: String,
    },
    /// Records that do not belong to one sweep, or a sweep with shards or targets missing.
    #[error("{0}")]
    Merge(MergeError),
    /// The records' range is no target range.
    #[error("{0}")]
    Range(super::sweep::RangeError),
}

/// Why the shards' records do not merge into one sweep.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MergeError {
    /// Two files whose records differ in what makes a sweep.
    #[error("{} and {} are not shards of one sweep: {differ}", path.display(), first.display())]
    NotOneSweep {
        /// The file whose record differs.
        path: PathBuf,
        /// The file of the first record.
        first: PathBuf,
        /// What differs.
        differ: ShardMismatch,
    },
    /// No files were given.
    #[error("no files to merge")]
    NoFiles,
    /// The one file given holds no record.
    #[error("{}: holds no sweep record", path.display())]
    NoRecord {
        /// The file.
        path: PathBuf,
    },
    /// None of the files given holds a record.
    #[error("none of the {files} files holds a sweep record")]
    NoRecords {
        /// How many files were given.
        files: usize,
    },
    /// Shards or targets missing from a merge that is not partial.
    #[error(
        "incomplete sweep {range} ({targets} targets in {shards} shards): missing shards [{}], {} \
         targets missing [{}] (re-run those shards, or merge with --partial)",
        missing_shards.join(", "),
        missing_targets.len(),
        missing_targets.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(", ")
    )]
    Incomplete {
        /// The sweep's range.
        range: String,
        /// Its targets.
        targets: usize,
        /// Its shards.
        shards: usize,
        /// The shards without a record (`k/n`).
        missing_shards: Vec<String>,
        /// The targets without a record.
        missing_targets: Vec<f64>,
    },
}

/// What differs between two records that are not of one sweep (the record's, then the first's).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShardMismatch {
    /// The criterion.
    #[error("criterion {0} vs {1}")]
    Criterion(Criterion, Criterion),
    /// The range of targets.
    #[error("range {0} vs {1}")]
    Range(String, String),
    /// The number of shards.
    #[error("{0} shards vs {1}")]
    Shards(usize, usize),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The JSON line of a record (no newline).
pub fn json_line(r: &SweepRecord) -> String {
    serde_json::to_string(r).expect("records serialise")
}

/// Append one record to a JSON-lines file (created if missing) and flush it, so that an
/// interrupted sweep keeps every finished target. A line that cannot be written whole (a
/// full disk) is cut off again: the file keeps its previous lines, none partial.
pub fn append_jsonl(path: &Path, r: &SweepRecord) -> Result<(), OutputError> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(io(path))?;
    let before = f.metadata().map_err(io(path))?.len();
    let line = json_line(r) + "\n";
    let written = f.write_all(line.as_bytes()).and_then(|()| f.sync_data());
    if written.is_err() {
        let _ = f.set_len(before);
    }
    written.map_err(io(path))
}

/// Write records as JSON lines (replacing the file atomically: it holds either its previous
/// lines or all of these).
pub fn write_jsonl(path: &Path, records: &[SweepRecord]) -> Result<(), OutputError> {
    let text: String = records.iter().map(|r| json_line(r) + "\n").collect();
    write_atomic(path, text.as_bytes()).map_err(io(path))
}

/// Read a JSON-lines file of records (blank lines skipped).
pub fn read_jsonl(path: &Path) -> Result<Vec<SweepRecord>, OutputError> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let r = serde_json::from_str(line).map_err(|e| OutputError::Parse {
            path: path.to_path_buf(),
            line: i + 1,
            message: e.to_string(),
        })?;
        out.push(r);
    }
    Ok(out)
}

/// Columns of [`write_csv`].
pub const CSV_HEADER: &str = "index,target,achieved,relative_error,reached,cot,objective,evaluations,seconds,completed,warm_start,q1,q2,q3,dq1,dq2,dq3,kp1,kp2,kd1,kd2,alpha,outcome";

/// Write records as CSV ([`CSV_HEADER`]).
pub fn write_csv(path: &Path, records: &[SweepRecord]) -> Result<(), OutputError> {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in records {
        let p = &r.params;
        let g = p.controller.standard_gains().to_table();
        let warm = r.warm_start.map(|w| w.to_string()).unwrap_or_default();
        let nums: Vec<String> =
            p.q0.iter()
                .chain(p.dq0.iter())
                .chain(g.iter())
                .map(|v| v.to_string())
                .collect();
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{:.3},{},{},{},\"{}\"\n",
            r.index,
            r.target,
            r.achieved,
            r.relative_error,
            r.reached,
            r.cot,
            r.objective,
            r.evaluations,
            r.seconds,
            r.completed,
            warm,
            nums.join(","),
            r.outcome.replace('"', "'")
        ));
    }
    write_atomic(path, s.as_bytes()).map_err(io(path))
}

/// The result of a merge.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// One record per target, in target order.
    pub records: Vec<SweepRecord>,
    /// Shards with no record at all, `K/N`.
    pub missing_shards: Vec<String>,
    /// Targets of the range without a record (of the shards present or not).
    pub missing_targets: Vec<f64>,
    /// Targets that appeared more than once (the record with the lower objective was kept).
    pub duplicates: usize,
}

/// Merge the records of the shards of one sweep: all must share the criterion, range and
/// shard count; a target seen twice (a shard re-run) keeps its lower-objective record. A file
/// without records (a shard whose block of targets is empty) adds nothing. Unless `partial`,
/// missing shards or targets are an error that names them.
pub fn merge(files: &[(PathBuf, Vec<SweepRecord>)], partial: bool) -> Result<Merged, OutputError> {
    let mut first: Option<(&Path, &SweepRecord)> = None;
    let mut by_index: BTreeMap<usize, SweepRecord> = BTreeMap::new();
    let mut duplicates = 0;
    for (path, records) in files {
        if records.is_empty() {
            // A shard without targets (more shards than targets) or one stopped before its
            // first target: the checks of missing shards and targets below name what lacks.
            continue;
        }
        for r in records {
            match first {
                None => first = Some((path, r)),
                Some((p0, r0)) => {
                    let differ = if r.criterion != r0.criterion {
                        Some(ShardMismatch::Criterion(r.criterion, r0.criterion))
                    } else if r.sweep.range != r0.sweep.range {
                        Some(ShardMismatch::Range(
                            r.sweep.range.clone(),
                            r0.sweep.range.clone(),
                        ))
                    } else if r.sweep.shards != r0.sweep.shards {
                        Some(ShardMismatch::Shards(r.sweep.shards, r0.sweep.shards))
                    } else {
                        None
                    };
                    if let Some(differ) = differ {
                        return Err(OutputError::Merge(MergeError::NotOneSweep {
                            path: path.clone(),
                            first: p0.to_path_buf(),
                            differ,
                        }));
                    }
                }
            }
            match by_index.get(&r.index) {
                Some(old) => {
                    duplicates += 1;
                    if r.objective < old.objective {
                        by_index.insert(r.index, r.clone());
                    }
                }
                None => {
                    by_index.insert(r.index, r.clone());
                }
            }
        }
    }
    let Some((_, r0)) = first else {
        return Err(OutputError::Merge(match files {
            [] => MergeError::NoFiles,
            [(path, _)] => MergeError::NoRecord { path: path.clone() },
            _ => MergeError::NoRecords { files: files.len() },
        }));
    };
    let (n, shards) = (r0.sweep.targets, r0.sweep.shards);
    let range = super::sweep::TargetRange::parse(&r0.sweep.range).map_err(OutputError::Range)?;
    let targets = range.targets();
    let mut missing_shards = Vec::new();
    for k in 1..=shards {
        let s = Shard {
            index: k,
            count: shards,
        };
        if !s.block(n).any(|i| by_index.contains_key(&i)) && !s.block(n).is_empty() {
            missing_shards.push(s.text());
        }
    }
    let missing_targets: Vec<f64> = (0..n)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| targets.get(i).copied().unwrap_or(f64::NAN))
        .collect();
    if !partial && (!missing_shards.is_empty() || !missing_targets.is_empty()) {
        return Err(OutputError::Merge(MergeError::Incomplete {
            range: r0.sweep.range.clone(),
            targets: n,
            shards,
            missing_shards,
            missing_targets,
        }));
    }
    Ok(Merged {
        records: by_index.into_values().collect(),
        missing_shards,
        missing_targets,
        duplicates,
    })
}

fn padded(lo: f64, hi: f64) -> std::ops::Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.06).max(1e-3 * hi.abs().max(1e-3));
    (lo - pad)..(hi + pad)
}

/// The SVG plot of a sweep: achieved against target (the diagonal and Table 1's span dashed;
/// filled dots reached within the tolerance, hollow not), and the cost of transport along it.
pub fn write_svg(path: &Path, records: &[SweepRecord], title: &str) -> Result<(), OutputError> {
    let perr = |e: &dyn std::fmt::Display| OutputError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let Some(first) = records.first() else {
        return Err(perr(&"no records"));
    };
    let c = first.criterion;
    let unit = c.unit();
    let (span_lo, span_hi) = report_span(c);
    let fin = |v: f64| v.is_finite();
    let xs = records.iter().map(|r| r.target);
    let (tlo, thi) = xs.fold((span_lo, span_hi), |(a, b), t| (a.min(t), b.max(t)));
    let (alo, ahi) = records
        .iter()
        .filter(|r| r.completed && fin(r.achieved))
        .fold((tlo, thi), |(a, b), r| {
            (a.min(r.achieved), b.max(r.achieved))
        });
    let cots: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| r.completed && fin(r.cot))
        .map(|r| (r.target, r.cot))
        .collect();
    let (clo, chi) = cots
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let xr = padded(tlo, thi);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| perr(&e))?;
        let (top, bottom) = root.split_vertically(560);
        let mut ch = ChartBuilder::on(&top)
            .caption(
                format!("{title}: achieved {c} against target"),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(xr.clone(), padded(alo, ahi))
            .map_err(|e| perr(&e))?;
        ch.configure_mesh()
            .x_desc(format!("target {c} ({unit})"))
            .y_desc(format!("achieved {c} ({unit})"))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| perr(&e))?;
        let (d0, d1) = (xr.start, xr.end);
        ch.draw_series(DashedLineSeries::new(
            [(d0, d0), (d1, d1)],
            6,
            4,
            BLACK.mix(0.6).stroke_width(1),
        ))
        .map_err(|e| perr(&e))?
        .label("achieved = target")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
        let ay = padded(alo, ahi);
        for s in [span_lo, span_hi] {
            ch.draw_series(DashedLineSeries::new(
                [(s, ay.start), (s, ay.end)],
                3,
                5,
                RED.mix(0.5).stroke_width(1),
            ))
            .map_err(|e| perr(&e))?;
        }
        ch.draw_series(std::iter::once(PathElement::new(
            Vec::<(f64, f64)>::new(),
            RED.mix(0.5),
        )))
        .map_err(|e| perr(&e))?
        .label(format!("report's Table 1 span {span_lo}–{span_hi} {unit}"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.mix(0.5)));
        let done: Vec<(f64, f64)> = records
            .iter()
            .filter(|r| r.completed && fin(r.achieved))
            .map(|r| (r.target, r.achieved))
            .collect();
        ch.draw_series(LineSeries::new(done.iter().copied(), BLUE.stroke_width(1)))
            .map_err(|e| perr(&e))?;
        ch.draw_series(
            records
                .iter()
                .filter(|r| r.reached)
                .map(|r| Circle::new((r.target, r.achieved), 4, BLUE.filled())),
        )
        .map_err(|e| perr(&e))?
        .label(format!(
            "reached (within {:.0} %)",
            100.0 * first.sweep.tolerance
        ))
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLUE.filled()));
        ch.draw_series(
            records
                .iter()
                .filter(|r| !r.reached && r.completed && fin(r.achieved))
                .map(|r| Circle::new((r.target, r.achieved), 5, BLUE.stroke_width(2))),
        )
        .map_err(|e| perr(&e))?
        .label("not reached (best walk found)")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLUE.stroke_width(2)));
        ch.configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|e| perr(&e))?;

        let mut cb = ChartBuilder::on(&bottom)
            .caption("cost of transport of the tuned gait", ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(xr, padded(clo.min(chi), chi.max(clo)))
            .map_err(|e| perr(&e))?;
        cb.configure_mesh()
            .x_desc(format!("target {c} ({unit})"))
            .y_desc("CoT (J/m)")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| perr(&e))?;
        cb.draw_series(LineSeries::new(
            cots.iter().copied(),
            RGBColor(0, 128, 64).stroke_width(1),
        ))
        .map_err(|e| perr(&e))?;
        cb.draw_series(
            cots.iter()
                .map(|&p| Circle::new(p, 3, RGBColor(0, 128, 64).filled())),
        )
        .map_err(|e| perr(&e))?;
        root.present().map_err(|e| perr(&e))?;
    }
    write_atomic(path, svg.as_bytes()).map_err(io(path))
}
