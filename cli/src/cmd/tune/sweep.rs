//! A sweep over a range of targets, optionally one shard of it.

use super::*;

use super::progress::Progress;

pub(super) fn run_sweep<M: Model>(
    a: &Args,
    c: &Common,
    from: Option<(WalkParams, String)>,
) -> Result<()> {
    let crit = c.spec_template.criterion;
    let range = match &a.range {
        Some(r) => TargetRange::parse(r).map_err(|e| anyhow::anyhow!("--range: {e}"))?,
        None => TargetRange::default_for(crit),
    };
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(|e| anyhow::anyhow!("--shard: {e}"))?,
        None => Shard::ALL,
    };
    let targets = range.targets();
    let block = shard.block(targets.len());
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/tune-sweep-{}", crit.name())));
    let stem = if shard.count > 1 {
        format!(
            "sweep-{}.shard-{}-of-{}",
            crit.name(),
            shard.index,
            shard.count
        )
    } else {
        format!("sweep-{}", crit.name())
    };
    let params_dir = dir.join("params");
    std::fs::create_dir_all(&params_dir)
        .with_context(|| format!("--out: cannot create folder {}", params_dir.display()))?;
    let jsonl = dir.join(format!("{stem}.jsonl"));
    std::fs::write(&jsonl, "")
        .with_context(|| format!("--out: cannot write {}", jsonl.display()))?;
    if block.is_empty() {
        bail!(
            "--shard {}: no targets (the range {} has {} targets for {} shards)",
            shard.text(),
            range.text(),
            targets.len(),
            shard.count
        );
    }
    let mid = targets[(block.start + block.end) / 2];
    let probe_spec = ObjectiveSpec {
        target: mid,
        ..c.spec_template
    };
    let (start, from_label) = resolve_start::<M>(&probe_spec, from)?;
    let plan = SweepPlan {
        spec: c.spec_template,
        range,
        shard,
        start,
        from: from_label.clone(),
        bounds: Bounds::default(),
        multistart: c.multistart,
        tolerance: c.tolerance,
    };
    let monitor = Arc::new(Monitor::new());
    let ms = &c.multistart;
    let progress = Progress::start(&monitor, a.json, &format!("{crit} sweep"));
    if !a.json {
        progress.println(format!(
            "sweep of steady {crit} over {} ({} targets{}), from {from_label}; {} starts × ≤ {} walks of {} steps per target",
            range.text(),
            targets.len(),
            if shard.count > 1 {
                format!(", shard {} = targets {}..={}", shard.text(), targets[block.start], targets[block.end - 1])
            } else {
                String::new()
            },
            ms.starts,
            ms.nm.max_evals,
            c.spec_template.steps
        ));
        progress.println(format!(
            "{:>8} {:>10} {:>9} {:>10} {:>8} {:>7} {:>8}  {}",
            "target", "achieved", "error", "CoT (J/m)", "walks", "time", "reached", "warm start"
        ));
    }
    let t0 = Instant::now();
    let mut write_err: Option<anyhow::Error> = None;
    let mut count = 0;
    let result = run_targets::<M>(&plan, &monitor, |r: &SweepRecord| {
        count += 1;
        progress.set_label(format!("{crit} {} ({count}/{})", r.target, block.len()));
        let pfile = params_dir.join(format!("{}-{}.toml", crit.name(), r.target));
        if let Err(e) = r.params.write(&pfile) {
            write_err.get_or_insert(e.into());
        }
        if let Err(e) = append_jsonl(&jsonl, r) {
            write_err.get_or_insert(e.into());
        }
        if !a.json {
            progress.println(format!(
                "{:>8} {:>10.5} {:>+8.2}% {:>10.3} {:>8} {:>6.1}s {:>8}  {}",
                r.target,
                r.achieved,
                100.0 * r.relative_error,
                r.cot,
                r.evaluations,
                r.seconds,
                if r.reached {
                    "yes"
                } else if r.completed {
                    "no"
                } else {
                    "fell"
                },
                r.warm_start
                    .map_or("start point".to_string(), |w| w.to_string())
            ));
        }
    });
    progress.finish();
    let records = result?;
    if let Some(e) = write_err {
        return Err(e);
    }
    let seconds = t0.elapsed().as_secs_f64();
    let files = write_sweep_files(
        &dir,
        &stem,
        &records,
        &format!("{crit} sweep {}", range.text()),
    )?;
    let interrupted = monitor.stopped();
    let summary = sweep_summary(
        &records,
        crit,
        Some(&range),
        Some(shard),
        &files,
        seconds,
        interrupted,
    );
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_sweep_summary(&summary, crit);
    }
    Ok(())
}

pub(super) fn write_sweep_files(
    dir: &Path,
    stem: &str,
    records: &[SweepRecord],
    title: &str,
) -> Result<Vec<PathBuf>> {
    let jsonl = dir.join(format!("{stem}.jsonl"));
    write_jsonl(&jsonl, records)?;
    let csv = dir.join(format!("{stem}.csv"));
    write_csv(&csv, records)?;
    let mut files = vec![jsonl, csv];
    if !records.is_empty() {
        let svg = dir.join(format!("{stem}.svg"));
        write_svg(&svg, records, title)?;
        files.push(svg);
    }
    Ok(files)
}

pub(super) fn sweep_summary(
    records: &[SweepRecord],
    crit: Criterion,
    range: Option<&TargetRange>,
    shard: Option<Shard>,
    files: &[PathBuf],
    seconds: f64,
    interrupted: bool,
) -> Value {
    let reached = reached_span(records);
    let achieved = achieved_span(records);
    let (lo, hi) = report_span(crit);
    let evaluations: u64 = records.iter().map(|r| r.evaluations).sum();
    json!({
        "criterion": crit.name(),
        "unit": crit.unit(),
        "range": range.map(|r| r.text()),
        "shard": shard.map(|s| s.text()),
        "targets": records.len(),
        "reached_targets": records.iter().filter(|r| r.reached).count(),
        "reached_span": reached.map(|(a, b)| [a, b]),
        "achieved_span": achieved.map(|(a, b)| [a, b]),
        "report_span": [lo, hi],
        "unreached": records.iter().filter(|r| !r.reached).map(|r| r.target).collect::<Vec<_>>(),
        "evaluations": evaluations,
        "seconds": seconds,
        "interrupted": interrupted,
        "files": files,
        "records": records,
    })
}

pub(super) fn print_sweep_summary(s: &Value, crit: Criterion) {
    let unit = crit.unit();
    let span = |v: &Value| match v.as_array() {
        Some(a) if a.len() == 2 => format!(
            "{:.4}–{:.4} {unit}",
            a[0].as_f64().unwrap_or(f64::NAN),
            a[1].as_f64().unwrap_or(f64::NAN)
        ),
        _ => "none".into(),
    };
    println!(
        "reached {} of {} targets within the tolerance: targets {}; achieved values span {}; the report's Table 1 spans {}",
        s["reached_targets"],
        s["targets"],
        span(&s["reached_span"]),
        span(&s["achieved_span"]),
        span(&s["report_span"])
    );
    let unreached = s["unreached"].as_array().map_or(0, |a| a.len());
    if unreached > 0 {
        println!("not reached: {}", s["unreached"]);
    }
    println!(
        "{} walks in {:.1} s{}",
        s["evaluations"],
        s["seconds"].as_f64().unwrap_or(0.0),
        if s["interrupted"].as_bool() == Some(true) {
            " — interrupted: the files hold the targets done"
        } else {
            ""
        }
    );
    if let Some(f) = s["files"].as_array() {
        let names: Vec<String> = f
            .iter()
            .filter_map(|v| v.as_str().map(String::from))
            .collect();
        println!("wrote {}", names.join(", "));
    }
}
