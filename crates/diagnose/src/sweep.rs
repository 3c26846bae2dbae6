//! Parameter sweeps: a cartesian grid of parameter values, split into
//! deterministic shards, run in parallel through a closure, stored as one
//! clonk sweep HDF5 file (docs/hdf5-schema.md, `clonk_file = "sweep"`) and
//! a text table; shard files merge back into exactly the unsharded result.
//!
//! - Axis syntax: `NAME=v1,v2,…` or `NAME=start:stop:n` (n points, ends
//!   included, `start + i (stop − start)/(n − 1)`).
//! - Case numbering: row-major over the axes in the order given, the last
//!   axis varying fastest; case `c` of a grid is the same on every machine.
//! - Shard `i/N` (0 ≤ i < N): the cases `c` with `c mod N = i`. Round robin
//!   rather than blocks, so that neighbouring (similarly expensive) cases
//!   spread over the shards.
//! - Runs: rayon over the shard's cases; results are stored by case index,
//!   so the output does not depend on thread count or scheduling.
//! - Merge: refuses parts of different sweeps (model, load case, grid axes
//!   bit for bit, metric names and units), mixed shard counts, a shard
//!   given twice, a case outside its shard or with parameter values that
//!   are not the grid's, and (unless partial merges are asked for) missing
//!   shards, which it names.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clonk_h5::{Attr, FileKind, H5File};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{DiagnoseError, Result};

/// One swept parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Model parameter, `element.field`.
    pub name: String,
    /// Unit of the values (`-` when not given).
    pub unit: String,
    pub values: Vec<f64>,
}

fn spec_err(item: &str, reason: impl Into<String>) -> DiagnoseError {
    DiagnoseError::Spec {
        item: item.to_string(),
        reason: reason.into(),
    }
}

fn parse_number(spec: &str, what: &str, s: &str) -> Result<f64> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| spec_err(spec, format!("{what} {:?} is not a number", s.trim())))?;
    if !v.is_finite() {
        return Err(spec_err(spec, format!("{what} {s:?} is not finite")));
    }
    Ok(v)
}

impl Axis {
    /// Parse `NAME=v1,v2,…` or `NAME=start:stop:n`.
    pub fn parse(spec: &str) -> Result<Self> {
        let (name, rhs) = spec
            .split_once('=')
            .ok_or_else(|| spec_err(spec, "expected NAME=v1,v2,… or NAME=start:stop:n"))?;
        let name = name.trim();
        if name.is_empty() || name.contains('/') {
            return Err(spec_err(spec, "parameter name empty or containing '/'"));
        }
        let rhs = rhs.trim();
        let values = if rhs.contains(':') {
            let parts: Vec<&str> = rhs.split(':').collect();
            if parts.len() != 3 {
                return Err(spec_err(spec, "a range is start:stop:n"));
            }
            let a = parse_number(spec, "start", parts[0])?;
            let b = parse_number(spec, "stop", parts[1])?;
            let n: usize = parts[2].trim().parse().map_err(|_| {
                spec_err(
                    spec,
                    format!("point count {:?} is not a whole number", parts[2]),
                )
            })?;
            match n {
                0 => return Err(spec_err(spec, "point count must be ≥ 1")),
                1 => vec![a],
                _ => (0..n)
                    .map(|i| {
                        if i == n - 1 {
                            b
                        } else {
                            a + (b - a) * i as f64 / (n - 1) as f64
                        }
                    })
                    .collect(),
            }
        } else {
            rhs.split(',')
                .enumerate()
                .map(|(i, s)| parse_number(spec, &format!("value {}", i + 1), s))
                .collect::<Result<Vec<f64>>>()?
        };
        Ok(Self {
            name: name.to_string(),
            unit: "-".to_string(),
            values,
        })
    }

    /// Set the unit.
    #[must_use]
    pub fn with_unit(mut self, unit: &str) -> Self {
        self.unit = unit.to_string();
        self
    }
}

/// The cartesian product of axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub axes: Vec<Axis>,
}

impl Grid {
    /// A grid; refuses no axes, an empty axis and a parameter named twice.
    pub fn new(axes: Vec<Axis>) -> Result<Self> {
        if axes.is_empty() {
            return Err(spec_err("grid", "no axes"));
        }
        for (i, a) in axes.iter().enumerate() {
            if a.values.is_empty() {
                return Err(spec_err(&a.name, "axis has no values"));
            }
            if axes[..i].iter().any(|b| b.name == a.name) {
                return Err(spec_err(&a.name, "parameter swept twice"));
            }
        }
        Ok(Self { axes })
    }
    /// Parse one axis per `--over` argument.
    pub fn parse<S: AsRef<str>>(specs: &[S]) -> Result<Self> {
        Self::new(
            specs
                .iter()
                .map(|s| Axis::parse(s.as_ref()))
                .collect::<Result<_>>()?,
        )
    }
    /// Number of cases.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }
    /// True for a grid without cases (never, for a grid from `new`).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Parameter values of case `c` (last axis fastest).
    pub fn point(&self, c: usize) -> Vec<f64> {
        let mut rem = c;
        let mut v = vec![0.0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            let n = a.values.len();
            v[k] = a.values[rem % n];
            rem /= n;
        }
        v
    }
    /// Parameter names in axis order.
    pub fn names(&self) -> Vec<String> {
        self.axes.iter().map(|a| a.name.clone()).collect()
    }
}

/// Shard `index` of `count` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parse `i/N` with `0 ≤ i < N`.
    pub fn parse(spec: &str) -> Result<Self> {
        let (i, n) = spec
            .split_once('/')
            .ok_or_else(|| spec_err(spec, "a shard is i/N (0 ≤ i < N)"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| spec_err(spec, format!("shard index {i:?} is not a whole number")))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| spec_err(spec, format!("shard count {n:?} is not a whole number")))?;
        if count == 0 || index >= count {
            return Err(spec_err(
                spec,
                format!("need 0 ≤ i < N, got i = {index}, N = {count} (shards are 0-based)"),
            ));
        }
        Ok(Self { index, count })
    }
    /// The cases of `grid` in this shard, ascending.
    pub fn cases(&self, grid: &Grid) -> Vec<usize> {
        (self.index..grid.len()).step_by(self.count).collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a sweep computes, independent of the shard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    pub base_model: String,
    pub load_case: String,
    pub grid: Grid,
    pub metric_names: Vec<String>,
    pub metric_units: Vec<String>,
}

/// One case's result from the user closure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseOutcome {
    /// One value per metric, in `metric_names` order.
    pub metrics: Vec<f64>,
    /// Run file written for the case, relative to the sweep file.
    pub case_file: Option<String>,
}

/// The rows of a sweep (all of it, one shard, or a merge). Equality is bit
/// for bit on the numbers (a failed case's NaN equals itself).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepTable {
    pub spec: SweepSpec,
    /// The shard these rows are; `None` for the whole grid or a merge.
    pub shard: Option<Shard>,
    /// Case indices of the rows, ascending.
    pub cases: Vec<usize>,
    /// Parameter values per row.
    pub values: Vec<Vec<f64>>,
    /// Metric values per row (NaN for a failed case).
    pub metrics: Vec<Vec<f64>>,
    /// `ok` or `failed: <reason>` per row.
    pub status: Vec<String>,
    /// Run file per row (`-` when none).
    pub case_files: Vec<String>,
}

fn same_bits(a: &[Vec<f64>], b: &[Vec<f64>]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.len() == y.len() && x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits())
        })
}

impl PartialEq for SweepTable {
    fn eq(&self, o: &Self) -> bool {
        self.spec == o.spec
            && self.shard == o.shard
            && self.cases == o.cases
            && same_bits(&self.values, &o.values)
            && same_bits(&self.metrics, &o.metrics)
            && self.status == o.status
            && self.case_files == o.case_files
    }
}

/// Run the cases of `shard` (all cases if `None`) in parallel. `case` gets
/// the case index and the parameter values; an error or a wrong number of
/// metrics marks that case failed (NaN metrics), the others go on.
pub fn run<F>(spec: &SweepSpec, shard: Option<Shard>, case: F) -> Result<SweepTable>
where
    F: Fn(usize, &[f64]) -> std::result::Result<CaseOutcome, String> + Sync,
{
    if spec.metric_names.len() != spec.metric_units.len() {
        return Err(spec_err(
            "metrics",
            format!(
                "{} names but {} units",
                spec.metric_names.len(),
                spec.metric_units.len()
            ),
        ));
    }
    if spec.metric_names.is_empty() {
        return Err(spec_err("metrics", "no metrics"));
    }
    let cases: Vec<usize> = match shard {
        Some(s) => {
            let c = s.cases(&spec.grid);
            if c.is_empty() {
                return Err(spec_err(
                    &s.to_string(),
                    format!("empty shard: the grid has only {} cases", spec.grid.len()),
                ));
            }
            c
        }
        None => (0..spec.grid.len()).collect(),
    };
    let k = spec.metric_names.len();
    let rows: Vec<(Vec<f64>, Vec<f64>, String, String)> = cases
        .par_iter()
        .map(|&c| {
            let p = spec.grid.point(c);
            let (m, status, file) = match case(c, &p) {
                Ok(o) if o.metrics.len() == k => (
                    o.metrics,
                    "ok".to_string(),
                    o.case_file.unwrap_or_else(|| "-".into()),
                ),
                Ok(o) => (
                    vec![f64::NAN; k],
                    format!("failed: {} metrics for {k} names", o.metrics.len()),
                    o.case_file.unwrap_or_else(|| "-".into()),
                ),
                Err(e) => (vec![f64::NAN; k], format!("failed: {e}"), "-".into()),
            };
            (p, m, status, file)
        })
        .collect();
    let mut t = SweepTable {
        spec: spec.clone(),
        shard,
        cases,
        values: Vec::new(),
        metrics: Vec::new(),
        status: Vec::new(),
        case_files: Vec::new(),
    };
    for (p, m, s, f) in rows {
        t.values.push(p);
        t.metrics.push(m);
        t.status.push(s);
        t.case_files.push(f);
    }
    Ok(t)
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

impl SweepTable {
    /// The clonk sweep HDF5 tree.
    pub fn to_h5(&self) -> Result<H5File> {
        let mut f = H5File::of_kind(FileKind::Sweep);
        let c = self.cases.len();
        let p = self.spec.grid.axes.len();
        let k = self.spec.metric_names.len();
        f.set_attr(
            "sweep",
            "base_model",
            Attr::Str(self.spec.base_model.clone()),
        )?;
        f.set_attr("sweep", "load_case", Attr::Str(self.spec.load_case.clone()))?;
        f.set_attr("sweep", "grid_size", Attr::I64(self.spec.grid.len() as i64))?;
        let shard = self.shard.map_or("all".to_string(), |s| s.to_string());
        f.set_attr("sweep", "shard", Attr::Str(shard))?;
        let names = self.spec.grid.names();
        let units: Vec<String> = self.spec.grid.axes.iter().map(|a| a.unit.clone()).collect();
        f.add_strings(
            "sweep/parameters/names",
            &strs(&names),
            "swept parameters, element.field",
        )?;
        f.add_strings(
            "sweep/parameters/units",
            &strs(&units),
            "unit of each parameter column",
        )?;
        let flat: Vec<f64> = self.values.iter().flatten().copied().collect();
        f.add_f64(
            "sweep/parameters/values",
            &flat,
            &[c, p],
            "mixed",
            "parameter values per case",
        )?;
        f.add_strings(
            "sweep/metrics/names",
            &strs(&self.spec.metric_names),
            "computed metrics",
        )?;
        f.add_strings(
            "sweep/metrics/units",
            &strs(&self.spec.metric_units),
            "unit of each metric column",
        )?;
        let flat: Vec<f64> = self.metrics.iter().flatten().copied().collect();
        f.add_f64(
            "sweep/metrics/values",
            &flat,
            &[c, k],
            "mixed",
            "metric values per case (NaN for a failed case)",
        )?;
        f.add_strings(
            "sweep/status",
            &strs(&self.status),
            "ok, or failed: <reason>",
        )?;
        f.add_strings(
            "sweep/case_files",
            &strs(&self.case_files),
            "run file of each case, relative to the sweep file (- for none)",
        )?;
        let idx: Vec<i64> = self.cases.iter().map(|&x| x as i64).collect();
        f.add_i64(
            "sweep/case_index",
            &idx,
            &[c],
            "-",
            "case number in the grid (row-major, last axis fastest)",
        )?;
        for (i, a) in self.spec.grid.axes.iter().enumerate() {
            let path = format!("sweep/grid/axis{i}");
            f.add_f64(
                &path,
                &a.values,
                &[a.values.len()],
                &a.unit,
                "values of one grid axis",
            )?;
            f.set_attr(&path, "parameter", Attr::Str(a.name.clone()))?;
        }
        Ok(f)
    }

    /// Rebuild from a clonk sweep tree; `file` names the source in errors.
    pub fn from_h5(f: &H5File, file: &Path) -> Result<Self> {
        let bad = |reason: String| DiagnoseError::SweepFile {
            file: file.to_path_buf(),
            reason,
        };
        let sig = |e: clonk_h5::H5Error| bad(e.to_string());
        let attr_str = |name: &str| -> Result<String> {
            f.attr("sweep", name)
                .map_err(sig)?
                .as_str()
                .map(str::to_string)
                .ok_or_else(|| bad(format!("/sweep attribute {name} is not a string")))
        };
        let names = f.strings("sweep/parameters/names").map_err(sig)?.to_vec();
        let p = names.len();
        let mut axes = Vec::with_capacity(p);
        for (i, name) in names.iter().enumerate() {
            let path = format!("sweep/grid/axis{i}");
            let ds = f.dataset(&path).map_err(sig)?;
            let (vals, _) = f.f64(&path).map_err(sig)?;
            let param = f
                .attr(&path, "parameter")
                .map_err(sig)?
                .as_str()
                .unwrap_or_default()
                .to_string();
            if &param != name {
                return Err(bad(format!(
                    "{path} is for parameter {param:?}, column {i} is {name:?}"
                )));
            }
            axes.push(Axis {
                name: name.clone(),
                unit: ds.unit().unwrap_or("-").to_string(),
                values: vals.to_vec(),
            });
        }
        let grid = Grid::new(axes).map_err(|e| bad(e.to_string()))?;
        let (idx, _) = f.i64("sweep/case_index").map_err(sig)?;
        let c = idx.len();
        let cases: Vec<usize> = idx.iter().map(|&x| x as usize).collect();
        let (pv, _) = f.f64("sweep/parameters/values").map_err(sig)?;
        let metric_names = f.strings("sweep/metrics/names").map_err(sig)?.to_vec();
        let metric_units = f.strings("sweep/metrics/units").map_err(sig)?.to_vec();
        let k = metric_names.len();
        let (mv, _) = f.f64("sweep/metrics/values").map_err(sig)?;
        if pv.len() != c * p || mv.len() != c * k {
            return Err(bad(format!(
                "{c} cases but parameter/metric matrices of {} and {} values",
                pv.len(),
                mv.len()
            )));
        }
        let shard_s = attr_str("shard")?;
        let shard = if shard_s == "all" {
            None
        } else {
            Some(Shard::parse(&shard_s).map_err(|e| bad(e.to_string()))?)
        };
        Ok(Self {
            spec: SweepSpec {
                base_model: attr_str("base_model")?,
                load_case: attr_str("load_case")?,
                grid,
                metric_names,
                metric_units,
            },
            shard,
            cases,
            values: pv.chunks(p.max(1)).map(<[f64]>::to_vec).collect(),
            metrics: mv.chunks(k.max(1)).map(<[f64]>::to_vec).collect(),
            status: f.strings("sweep/status").map_err(sig)?.to_vec(),
            case_files: f.strings("sweep/case_files").map_err(sig)?.to_vec(),
        })
    }

    /// Write the sweep file atomically (temporary name, then rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        self.to_h5()?.write(path)?;
        Ok(())
    }

    /// Read a sweep file, checking its kind and shapes.
    pub fn read(path: &Path) -> Result<Self> {
        let f = H5File::read_kind(path, FileKind::Sweep)?;
        Self::from_h5(&f, path)
    }

    /// The values of one metric, row by row.
    pub fn metric(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.spec.metric_names.iter().position(|n| n == name)?;
        Some(self.metrics.iter().map(|r| r[k]).collect())
    }

    /// A two-axis grid as a map: one line per value of the first axis, one
    /// column per value of the second, each cell `cell(metrics row)` (e.g.
    /// the solution type of seed 000 Table 4 from the impact counts).
    /// Cells of cases not in the table read `?`, failed cases `failed`.
    pub fn pivot<F>(&self, cell: F) -> Result<String>
    where
        F: Fn(&[f64]) -> String,
    {
        let axes = &self.spec.grid.axes;
        if axes.len() != 2 {
            return Err(spec_err(
                "pivot",
                format!("needs a grid of 2 axes, this one has {}", axes.len()),
            ));
        }
        let (a, b) = (&axes[0], &axes[1]);
        let nb = b.values.len();
        let mut cells = vec![vec!["?".to_string(); nb]; a.values.len()];
        for (r, &c) in self.cases.iter().enumerate() {
            cells[c / nb][c % nb] = if self.status[r] == "ok" {
                cell(&self.metrics[r])
            } else {
                "failed".into()
            };
        }
        let mut rows = vec![std::iter::once(format!("{} \\ {}", a.name, b.name))
            .chain(b.values.iter().map(|v| format!("{v}")))
            .collect::<Vec<_>>()];
        for (i, v) in a.values.iter().enumerate() {
            rows.push(
                std::iter::once(format!("{v}"))
                    .chain(cells[i].iter().cloned())
                    .collect(),
            );
        }
        let w: Vec<usize> = (0..=nb)
            .map(|j| rows.iter().map(|r| r[j].chars().count()).max().unwrap_or(0))
            .collect();
        let mut s = String::new();
        for r in &rows {
            let line: Vec<String> = r
                .iter()
                .enumerate()
                .map(|(j, x)| format!("{x:>w$}", w = w[j]))
                .collect();
            s.push_str(line.join("  ").trim_end());
            s.push('\n');
        }
        Ok(s)
    }

    /// A fixed-width text table: case, parameters, metrics, status.
    pub fn text_table(&self) -> String {
        let mut head: Vec<String> = vec!["case".into()];
        head.extend(
            self.spec
                .grid
                .axes
                .iter()
                .map(|a| format!("{} [{}]", a.name, a.unit)),
        );
        head.extend(
            self.spec
                .metric_names
                .iter()
                .zip(&self.spec.metric_units)
                .map(|(n, u)| format!("{n} [{u}]")),
        );
        head.push("status".into());
        let mut rows = vec![head];
        for r in 0..self.cases.len() {
            let mut row = vec![self.cases[r].to_string()];
            row.extend(self.values[r].iter().map(|v| format!("{v}")));
            row.extend(self.metrics[r].iter().map(|v| format!("{v:.6e}")));
            row.push(self.status[r].clone());
            rows.push(row);
        }
        let ncol = rows[0].len();
        let width: Vec<usize> = (0..ncol)
            .map(|j| rows.iter().map(|r| r[j].chars().count()).max().unwrap_or(0))
            .collect();
        let mut s = String::new();
        for r in &rows {
            for (j, cell) in r.iter().enumerate() {
                if j + 1 == ncol {
                    let _ = write!(s, "{cell}");
                } else {
                    let _ = write!(s, "{cell:>w$}  ", w = width[j]);
                }
            }
            s.push('\n');
        }
        s
    }
}

fn merge_err(reason: String) -> DiagnoseError {
    DiagnoseError::Merge { reason }
}

/// Merge shard tables into one, in case order. `labels` name the parts in
/// messages (file names). With `allow_partial`, missing shards are
/// accepted and the result holds the cases present.
pub fn merge(parts: &[SweepTable], labels: &[String], allow_partial: bool) -> Result<SweepTable> {
    let first = parts
        .first()
        .ok_or_else(|| merge_err("no sweep files given".into()))?;
    let label = |i: usize| {
        labels
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("part {i}"))
    };
    let count = first.shard.map_or(1, |s| s.count);
    let mut seen_shard = vec![None::<usize>; count];
    for (i, t) in parts.iter().enumerate() {
        let what = |x: &str| {
            merge_err(format!(
                "{} and {} differ in {x}: not shards of one sweep",
                label(0),
                label(i)
            ))
        };
        if t.spec.base_model != first.spec.base_model {
            return Err(what("base model"));
        }
        if t.spec.load_case != first.spec.load_case {
            return Err(what("load case"));
        }
        let same_grid = t.spec.grid.axes.len() == first.spec.grid.axes.len()
            && t.spec
                .grid
                .axes
                .iter()
                .zip(&first.spec.grid.axes)
                .all(|(a, b)| {
                    a.name == b.name
                        && a.unit == b.unit
                        && a.values.len() == b.values.len()
                        && a.values
                            .iter()
                            .zip(&b.values)
                            .all(|(x, y)| x.to_bits() == y.to_bits())
                });
        if !same_grid {
            return Err(what("grid (parameter names, units or values)"));
        }
        if t.spec.metric_names != first.spec.metric_names
            || t.spec.metric_units != first.spec.metric_units
        {
            return Err(what("metrics (names or units)"));
        }
        let s = t.shard.unwrap_or(Shard { index: 0, count: 1 });
        if s.count != count {
            return Err(merge_err(format!(
                "{} is shard {s}, {} is of {count} shards: mixed shard counts",
                label(i),
                label(0)
            )));
        }
        if let Some(j) = seen_shard[s.index] {
            return Err(merge_err(format!(
                "shard {s} given twice ({} and {})",
                label(j),
                label(i)
            )));
        }
        seen_shard[s.index] = Some(i);
        let want = s.cases(&t.spec.grid);
        if t.cases != want {
            return Err(merge_err(format!(
                "{} (shard {s}) holds cases {:?}…, not the {} cases of that shard",
                label(i),
                &t.cases[..t.cases.len().min(8)],
                want.len()
            )));
        }
        for (r, &c) in t.cases.iter().enumerate() {
            let p = t.spec.grid.point(c);
            if t.values[r].len() != p.len()
                || t.values[r]
                    .iter()
                    .zip(&p)
                    .any(|(a, b)| a.to_bits() != b.to_bits())
            {
                return Err(merge_err(format!(
                    "{}: case {c} has parameter values {:?}, the grid says {p:?}",
                    label(i),
                    t.values[r]
                )));
            }
        }
    }
    let missing: Vec<String> = seen_shard
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() && !allow_partial {
        return Err(merge_err(format!(
            "missing shard{} {} of {count}",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", ")
        )));
    }
    let mut rows: Vec<(usize, usize, usize)> = parts
        .iter()
        .enumerate()
        .flat_map(|(i, t)| t.cases.iter().enumerate().map(move |(r, &c)| (c, i, r)))
        .collect();
    rows.sort_unstable();
    let mut out = SweepTable {
        spec: first.spec.clone(),
        shard: None,
        cases: Vec::with_capacity(rows.len()),
        values: Vec::new(),
        metrics: Vec::new(),
        status: Vec::new(),
        case_files: Vec::new(),
    };
    for (c, i, r) in rows {
        let t = &parts[i];
        out.cases.push(c);
        out.values.push(t.values[r].clone());
        out.metrics.push(t.metrics[r].clone());
        out.status.push(t.status[r].clone());
        out.case_files.push(t.case_files[r].clone());
    }
    Ok(out)
}

/// Read and merge sweep files (errors name the files).
pub fn merge_files(paths: &[PathBuf], allow_partial: bool) -> Result<SweepTable> {
    let parts = paths
        .iter()
        .map(|p| SweepTable::read(p))
        .collect::<Result<Vec<_>>>()?;
    let labels: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    merge(&parts, &labels, allow_partial)
}
