//! The aggregate of a sweep's finished cells: `aggregate.csv`, `cells.csv`,
//! `aggregate.json`, `aggregate.md`, and `timing.json` apart.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::stats::{self, Welch};

use super::record::{CellComparison, CellRecord, MissingCell};
use super::{Cell, Dimension, Sweep};
/// One row of `cells.csv`: one finished cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellRow {
    /// The cell's folder name.
    pub cell: String,
    /// Its index in each dimension.
    pub point: Vec<usize>,
    /// Its labels, one per dimension.
    pub labels: Vec<String>,
    /// Its master seed.
    pub seed: u64,
    /// Each condition's mean reward per trial, in the cell's order.
    pub means: Vec<(String, f64)>,
    /// Compared condition − baseline.
    pub comparison: Option<CellComparison>,
    /// Class counts of the compared condition (good, moderate, poor).
    pub classes: Option<(usize, usize, usize)>,
}

/// One row of `aggregate.csv`: one grid point, its finished seeds pooled.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointRow {
    /// Its index in each dimension.
    pub point: Vec<usize>,
    /// Its labels, one per dimension.
    pub labels: Vec<String>,
    /// Seeds finished of those planned.
    pub seeds_done: usize,
    /// Each condition's mean over the pooled lifetimes.
    pub means: Vec<(String, f64)>,
    /// Compared − baseline, over the pooled lifetimes.
    pub difference: Option<f64>,
    /// Pooled lifetimes the compared condition won.
    pub ahead: usize,
    /// Pooled lifetimes compared.
    pub lifetimes: usize,
    /// Welch's t-test on the pooled lifetime means.
    pub welch: Option<Welch>,
    /// Pooled class counts of the compared condition (good, moderate, poor).
    pub classes: Option<(usize, usize, usize)>,
}

/// The sweep's aggregate: `aggregate.json`, and the rows of the CSV and Markdown
/// tables and of the heat maps. Nothing in it depends on how or where the cells ran.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Aggregate {
    /// The sweep's name.
    pub sweep: String,
    /// Its dimensions.
    pub dimensions: Vec<Dimension>,
    /// Its seeds.
    pub seeds: Vec<u64>,
    /// The compared condition and the baseline (`None` when no cell had both).
    pub compared: Option<(String, String)>,
    /// Cells planned.
    pub cells_planned: usize,
    /// Cells finished.
    pub cells_done: usize,
    /// Whether every cell is finished.
    pub complete: bool,
    /// The cells not finished.
    pub missing: Vec<MissingCell>,
    /// One row per finished cell.
    pub cells: Vec<CellRow>,
    /// One row per grid point with a finished cell.
    pub points: Vec<PointRow>,
}

impl Aggregate {
    /// The aggregate of `records` (finished cells) of `sweep`.
    pub fn new(sweep: &Sweep, records: &[CellRecord], missing: &[MissingCell]) -> Aggregate {
        let point_of: BTreeMap<usize, &Cell> = sweep.cells.iter().map(|c| (c.index, c)).collect();
        let compared = records
            .iter()
            .find_map(|r| r.comparison.as_ref())
            .map(|c| (c.condition.clone(), c.baseline.clone()));
        let classes_of = |r: &CellRecord| {
            let c = r.comparison.as_ref()?;
            let n = r.conditions.iter().find(|n| n.name == c.condition)?;
            Some((n.good, n.moderate, n.poor))
        };
        let mut cells = Vec::new();
        let mut by_point: BTreeMap<Vec<usize>, Vec<&CellRecord>> = BTreeMap::new();
        for r in records {
            let Some(cell) = point_of.get(&r.index) else {
                continue;
            };
            cells.push(CellRow {
                cell: r.cell.clone(),
                point: cell.point.clone(),
                labels: r.labels.iter().map(|l| l.1.clone()).collect(),
                seed: r.seed,
                means: r
                    .conditions
                    .iter()
                    .map(|c| (c.name.clone(), c.mean))
                    .collect(),
                comparison: r.comparison.clone(),
                classes: classes_of(r),
            });
            by_point.entry(cell.point.clone()).or_default().push(r);
        }
        let points = by_point
            .into_iter()
            .map(|(point, rs)| {
                let labels = rs[0].labels.iter().map(|l| l.1.clone()).collect();
                let names: Vec<String> = rs[0].conditions.iter().map(|c| c.name.clone()).collect();
                let pooled = |name: &str| -> Vec<f64> {
                    rs.iter()
                        .filter_map(|r| r.conditions.iter().find(|c| c.name == name))
                        .flat_map(|c| c.lifetime_means.iter().copied())
                        .collect()
                };
                let means: Vec<(String, f64)> = names
                    .iter()
                    .map(|n| (n.clone(), stats::mean(&pooled(n))))
                    .collect();
                let (mut difference, mut welch) = (None, None);
                let (mut ahead, mut lifetimes) = (0, 0);
                let mut classes = None;
                if let Some((a, b)) = &compared {
                    let (pa, pb) = (pooled(a), pooled(b));
                    if !pa.is_empty() && !pb.is_empty() {
                        difference = Some(stats::mean(&pa) - stats::mean(&pb));
                        welch = stats::welch(&pa, &pb);
                    }
                    for r in &rs {
                        if let Some(c) = &r.comparison {
                            ahead += c.ahead;
                            lifetimes += c.lifetimes;
                        }
                        if let Some((g, m, p)) = classes_of(r) {
                            let (g0, m0, p0) = classes.unwrap_or((0, 0, 0));
                            classes = Some((g0 + g, m0 + m, p0 + p));
                        }
                    }
                }
                PointRow {
                    point,
                    labels,
                    seeds_done: rs.len(),
                    means,
                    difference,
                    ahead,
                    lifetimes,
                    welch,
                    classes,
                }
            })
            .collect();
        Aggregate {
            sweep: sweep.name.clone(),
            dimensions: sweep.dimensions.clone(),
            seeds: sweep.seeds.clone(),
            compared,
            cells_planned: sweep.cells.len(),
            cells_done: cells.len(),
            complete: missing.is_empty(),
            missing: missing.to_vec(),
            cells,
            points,
        }
    }

    fn condition_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for row in &self.cells {
            for (n, _) in &row.means {
                if !names.contains(n) {
                    names.push(n.clone());
                }
            }
        }
        names
    }

    fn opt(x: Option<f64>) -> String {
        x.map_or(String::new(), |v| v.to_string())
    }

    /// `cells.csv`: `cell,<dimensions…>,seed,<condition>_mean…,difference,ahead,
    /// lifetimes,t,df,p,good,moderate,poor`, written by the `csv` crate as
    /// `trials.csv` is (a field quoted only when it holds a comma, a quote or a line
    /// break).
    pub fn cells_csv(&self) -> Result<String, csv::Error> {
        let names = self.condition_names();
        let mut header: Vec<String> = vec!["cell".into()];
        header.extend(self.dimensions.iter().map(|d| d.name.clone()));
        header.push("seed".into());
        header.extend(names.iter().map(|n| format!("{n}_mean")));
        header.extend(
            [
                "difference",
                "ahead",
                "lifetimes",
                "t",
                "df",
                "p",
                "good",
                "moderate",
                "poor",
            ]
            .map(String::from),
        );
        let mut records = vec![header];
        for row in &self.cells {
            let mut f: Vec<String> = vec![row.cell.clone()];
            f.extend(row.labels.iter().cloned());
            f.push(row.seed.to_string());
            for n in &names {
                f.push(Self::opt(row.means.iter().find(|m| &m.0 == n).map(|m| m.1)));
            }
            let c = row.comparison.as_ref();
            f.push(Self::opt(c.map(|c| c.difference)));
            f.push(c.map_or(String::new(), |c| c.ahead.to_string()));
            f.push(c.map_or(String::new(), |c| c.lifetimes.to_string()));
            let w = c.and_then(|c| c.welch);
            f.push(Self::opt(w.map(|w| w.t)));
            f.push(Self::opt(w.map(|w| w.df)));
            f.push(Self::opt(w.map(|w| w.p)));
            Self::push_classes(&mut f, row.classes);
            records.push(f);
        }
        csv_text(records)
    }

    /// `aggregate.csv`: `<dimensions…>,seeds_done,<condition>_mean…,difference,ahead,
    /// lifetimes,t,df,p,good,moderate,poor`, the seeds of each point pooled, written by
    /// the `csv` crate as `cells.csv` is.
    pub fn points_csv(&self) -> Result<String, csv::Error> {
        let names = self.condition_names();
        let mut header: Vec<String> = self.dimensions.iter().map(|d| d.name.clone()).collect();
        header.push("seeds_done".into());
        header.extend(names.iter().map(|n| format!("{n}_mean")));
        header.extend(
            [
                "difference",
                "ahead",
                "lifetimes",
                "t",
                "df",
                "p",
                "good",
                "moderate",
                "poor",
            ]
            .map(String::from),
        );
        let mut records = vec![header];
        for row in &self.points {
            let mut f: Vec<String> = row.labels.clone();
            f.push(row.seeds_done.to_string());
            for n in &names {
                f.push(Self::opt(row.means.iter().find(|m| &m.0 == n).map(|m| m.1)));
            }
            f.push(Self::opt(row.difference));
            let compared = self.compared.is_some();
            f.push(if compared {
                row.ahead.to_string()
            } else {
                String::new()
            });
            f.push(if compared {
                row.lifetimes.to_string()
            } else {
                String::new()
            });
            f.push(Self::opt(row.welch.map(|w| w.t)));
            f.push(Self::opt(row.welch.map(|w| w.df)));
            f.push(Self::opt(row.welch.map(|w| w.p)));
            Self::push_classes(&mut f, row.classes);
            records.push(f);
        }
        csv_text(records)
    }

    fn push_classes(f: &mut Vec<String>, classes: Option<(usize, usize, usize)>) {
        match classes {
            Some((g, m, p)) => f.extend([g.to_string(), m.to_string(), p.to_string()]),
            None => f.extend([String::new(), String::new(), String::new()]),
        }
    }

    /// `aggregate.md`: the points as a Markdown table (3 decimals, p in scientific
    /// notation), then the missing cells.
    pub fn markdown(&self) -> String {
        let names = self.condition_names();
        let mut header: Vec<String> = self.dimensions.iter().map(|d| d.name.clone()).collect();
        header.extend(names.iter().cloned());
        if let Some((a, b)) = &self.compared {
            header.push(format!("{a} − {b}"));
            header.push("lifetimes won".into());
            header.push("Welch p".into());
            header.push("good / moderate / poor".into());
        }
        let mut out = format!("| {} |\n", header.join(" | "));
        let align: Vec<&str> = header
            .iter()
            .enumerate()
            .map(|(i, _)| {
                if i < self.dimensions.len() {
                    "---"
                } else {
                    "---:"
                }
            })
            .collect();
        out.push_str(&format!("|{}|\n", align.join("|")));
        for row in &self.points {
            let mut f: Vec<String> = row.labels.clone();
            for n in &names {
                f.push(mean_cell(&row.means, n));
            }
            if self.compared.is_some() {
                f.push(row.difference.map_or("".into(), |d| format!("{d:+.3}")));
                f.push(format!("{} / {}", row.ahead, row.lifetimes));
                f.push(row.welch.map_or("".into(), |w| format!("{:.1e}", w.p)));
                f.push(
                    row.classes
                        .map_or("".into(), |(g, m, p)| format!("{g} / {m} / {p}")),
                );
            }
            out.push_str(&format!("| {} |\n", f.join(" | ")));
        }
        if self.seeds.len() > 1 {
            out.push_str(&self.per_seed_markdown(&names));
        }
        if !self.missing.is_empty() {
            out.push_str(&format!(
                "\n{} of {} cells missing: {}\n",
                self.missing.len(),
                self.cells_planned,
                self.missing
                    .iter()
                    .map(|m| format!("{} ({})", m.cell, m.status))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        out
    }
}

impl Aggregate {
    /// The per-seed section of `aggregate.md` (sweeps of more than one seed): for each
    /// grid point, one row per finished seed (each condition's mean, the difference,
    /// lifetimes won, Welch p of that seed's 30 + 30 lifetimes), then the mean ± sample
    /// sd over those seeds of the per-seed figures. The pooled table above tests the
    /// pooled lifetimes; this one shows how much a single seed's run varies.
    fn per_seed_markdown(&self, names: &[String]) -> String {
        let mut out = String::from("\nPer master seed (mean ± sd: over the seeds' figures):\n");
        for point in &self.points {
            let rows: Vec<&CellRow> = self
                .cells
                .iter()
                .filter(|c| c.point == point.point)
                .collect();
            let mut header: Vec<String> = vec!["seed".into()];
            header.extend(names.iter().cloned());
            if let Some((a, b)) = &self.compared {
                header.push(format!("{a} − {b}"));
                header.push("lifetimes won".into());
                header.push("Welch p".into());
            }
            if !self.dimensions.is_empty() {
                out.push_str(&format!("\n{}:\n", point.labels.join(", ")));
            }
            out.push_str(&format!("\n| {} |\n", header.join(" | ")));
            out.push_str(&format!("|{}|\n", vec!["---:"; header.len()].join("|")));
            for row in &rows {
                let mut f = vec![row.seed.to_string()];
                for n in names {
                    f.push(mean_cell(&row.means, n));
                }
                if self.compared.is_some() {
                    let c = row.comparison.as_ref();
                    f.push(c.map_or("".into(), |c| format!("{:+.3}", c.difference)));
                    f.push(c.map_or("".into(), |c| format!("{} / {}", c.ahead, c.lifetimes)));
                    f.push(
                        c.and_then(|c| c.welch)
                            .map_or("".into(), |w| format!("{:.1e}", w.p)),
                    );
                }
                out.push_str(&format!("| {} |\n", f.join(" | ")));
            }
            let spread = |xs: Vec<f64>, decimals: usize| -> String {
                if xs.is_empty() {
                    return String::new();
                }
                let sd = stats::sample_sd(&xs);
                if sd.is_finite() {
                    format!("{:.*} ± {:.*}", decimals, stats::mean(&xs), decimals, sd)
                } else {
                    format!("{:.*}", decimals, stats::mean(&xs))
                }
            };
            let mut f = vec![format!("mean ± sd ({} seeds)", rows.len())];
            for n in names {
                let xs = rows
                    .iter()
                    .filter_map(|r| r.means.iter().find(|m| &m.0 == n).map(|m| m.1))
                    .collect();
                f.push(spread(xs, 3));
            }
            if self.compared.is_some() {
                let cs: Vec<&CellComparison> =
                    rows.iter().filter_map(|r| r.comparison.as_ref()).collect();
                f.push(spread(cs.iter().map(|c| c.difference).collect(), 3));
                f.push(spread(cs.iter().map(|c| c.ahead as f64).collect(), 1));
                f.push(String::new());
            }
            out.push_str(&format!("| {} |\n", f.join(" | ")));
        }
        out
    }
}

/// Wall time and core-hours of the finished cells (`timing.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Cells timed.
    pub cells: usize,
    /// Sum of the cells' wall times, s.
    pub cell_seconds: f64,
    /// Sum of wall time × threads over the cells: the CPU time they held, s.
    pub core_seconds: f64,
    /// `core_seconds` in hours.
    pub core_hours: f64,
    /// CPU time the cells used (user + system), s, where it was measured.
    pub cpu_seconds: f64,
    /// `cpu_seconds` in hours.
    pub cpu_hours: f64,
    /// From the first cell's start to the last one's end, s (the sweep's wall time
    /// when its cells ran in one go).
    pub span_seconds: f64,
    /// The machines the cells ran on, and how many each.
    pub hosts: BTreeMap<String, usize>,
}

impl Timing {
    pub(super) fn of(records: &[CellRecord]) -> Timing {
        let t = records.iter().map(|r| &r.timing);
        let cell_seconds = t.clone().map(|t| t.wall_seconds).sum();
        let core_seconds: f64 = t.clone().map(|t| t.wall_seconds * t.threads as f64).sum();
        let cpu_seconds: f64 = t.clone().filter_map(|t| t.cpu_seconds).sum();
        let first = t
            .clone()
            .map(|t| t.started_unix)
            .fold(f64::INFINITY, f64::min);
        let last = t
            .clone()
            .map(|t| t.finished_unix)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut hosts = BTreeMap::new();
        for t in t {
            *hosts.entry(t.host.clone()).or_insert(0) += 1;
        }
        Timing {
            cells: records.len(),
            cell_seconds,
            core_seconds,
            core_hours: core_seconds / 3600.0,
            cpu_seconds,
            cpu_hours: cpu_seconds / 3600.0,
            span_seconds: if records.is_empty() {
                0.0
            } else {
                last - first
            },
            hosts,
        }
    }
}

/// What [`Sweep::merge`] built.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The aggregate written.
    pub aggregate: Aggregate,
    /// The cells' timing.
    pub timing: Timing,
    /// The cells not finished.
    pub missing: Vec<MissingCell>,
}

/// A table cell: the mean of the condition `name` in `means` to 3 decimals, empty when
/// that condition has none.
fn mean_cell(means: &[(String, f64)], name: &str) -> String {
    means
        .iter()
        .find(|m| m.0 == name)
        .map_or(String::new(), |m| format!("{:.3}", m.1))
}

/// The text of a CSV table (`cells.csv`, `aggregate.csv`): its records, the header
/// first, written by the `csv` crate as `trials.csv` is: comma-separated, `\n` after
/// every record, a field quoted only when it holds a comma, a quote (doubled inside)
/// or a line break (`\n` or `\r`). Every record must have the header's length.
fn csv_text(records: Vec<Vec<String>>) -> Result<String, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for record in &records {
        writer.write_record(record)?;
    }
    let bytes = writer.into_inner().map_err(|e| e.into_error())?;
    // Every field was a `String`, so the bytes are UTF-8.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

#[cfg(test)]
mod tests {
    use super::csv_text;

    /// The quoting `cells.csv` and `aggregate.csv` had before they went through the
    /// `csv` crate.
    fn hand_written(records: &[Vec<String>]) -> String {
        let field = |text: &String| {
            if text.contains([',', '"', '\n']) {
                format!("\"{}\"", text.replace('"', "\"\""))
            } else {
                text.clone()
            }
        };
        let line = |r: &Vec<String>| r.iter().map(field).collect::<Vec<_>>().join(",") + "\n";
        records.iter().map(line).collect()
    }

    #[test]
    fn the_csv_crate_writes_the_bytes_the_hand_written_tables_did() {
        let fields = [
            "",
            "0.25",
            "-1.5e-7",
            "NaN",
            "a b",
            " padded ",
            "a,b",
            "say \"hi\"",
            "\"",
            "two\nlines",
            "#hash",
            "'single'",
            "σ − μ",
            "x;y\t",
        ];
        let records: Vec<Vec<String>> = fields
            .iter()
            .map(|a| fields.iter().map(|b| format!("{a}{b}")).collect())
            .collect();
        assert_eq!(csv_text(records.clone()).unwrap(), hand_written(&records));
        // The one difference: a carriage return is quoted now (it was left bare, which
        // CSV readers take as the end of the record).
        let cr = vec![vec!["a\rb".to_string(), "c".to_string()]];
        assert_eq!(csv_text(cr).unwrap(), "\"a\rb\",c\n");
    }
}
