//! Planning a sweep: its file's text, its axes and lists, every cell resolved.

use std::path::Path;

use serde::Deserialize;

use crate::error::SimError;
use crate::experiment_file::{Loaded, Source};
use crate::reproduce::Outputs;

use super::{Cell, Dimension, MAX_CELLS, SlurmSection, Sweep};
/// `[[axis]]`: one dimension of the grid.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisEntry {
    /// How the tables and figures call it (default: its keys' last parts).
    name: Option<String>,
    /// The key it sets.
    key: Option<String>,
    /// Or the keys it sets together.
    keys: Option<Vec<String>>,
    /// Its values: with one key, that key's value; with several, an array of one
    /// value per key, or one value set on every key.
    values: Vec<toml::Spanned<toml::Value>>,
    /// How the tables and figures call each value (default: the value).
    labels: Option<Vec<String>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFileText {
    experiment: Option<String>,
    seeds: Option<toml::Spanned<Vec<toml::Spanned<u64>>>>,
    outputs: Option<Outputs>,
    tasks: Option<toml::Spanned<u32>>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    axis: Vec<toml::Spanned<AxisEntry>>,
    #[serde(default)]
    cell: Vec<toml::Spanned<toml::Table>>,
    #[serde(default)]
    slurm: SlurmSection,
}

/// A TOML value as a short label: `0.25`, `1`, `east`, `0.05-1`.
pub fn value_label(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => s.clone(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Array(a) => a.iter().map(value_label).collect::<Vec<_>>().join("-"),
        other => other.to_string(),
    }
}

/// `text` with every character that is not `[A-Za-z0-9._=,+-]` replaced by `_`.
fn file_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=,+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The dotted keys and values of a table of overrides (`learner.eta_mu = 0.3` and
/// `[x] learner = { eta_mu = 0.3 }` alike), in the table's order.
fn flatten(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(t) => flatten(t, &path, out),
            v => out.push((path, v.clone())),
        }
    }
}

/// One override of a cell: the key, its value, and where the sweep file gave it.
#[derive(Clone, Debug)]
struct Assignment {
    key: String,
    value: toml::Value,
    origin: String,
}

/// An axis's or list's values, each a set of assignments and where the file gives it.
struct Choices {
    dimension: Dimension,
    options: Vec<Vec<Assignment>>,
    origins: Vec<String>,
}

impl Sweep {
    /// Plans the sweep in `source`; its `experiment` path is relative to `dir`.
    pub fn plan(source: Source, dir: &Path) -> Result<Sweep, SimError> {
        let text: SweepFileText = toml::from_str(&source.text)
            .map_err(|e| SimError::Experiment(source.toml_error(&e)))?;
        let at = |span: std::ops::Range<usize>| {
            let (line, _) = source.line_col(span.start);
            format!("{} line {line}", source.name)
        };
        let fail = |span: std::ops::Range<usize>, message: String| {
            SimError::Experiment(source.at(span, &message))
        };
        let base = match &text.experiment {
            Some(file) => Loaded::read(&dir.join(file))?,
            None => Loaded::builtin(),
        };

        let mut fixed = Vec::new();
        let mut set = Vec::new();
        flatten(&text.set, "", &mut set);
        for (key, value) in set {
            let origin = match source.span_of(&format!("set.{key}")) {
                Some(span) => format!("{} (set.{key})", at(span)),
                None => format!("{} [set] {key}", source.name),
            };
            fixed.push(Assignment { key, value, origin });
        }

        let mut dims: Vec<Choices> = Vec::new();
        if !text.cell.is_empty() {
            let mut labels = Vec::new();
            let mut values = Vec::new();
            let mut options = Vec::new();
            let mut origins = Vec::new();
            for (i, cell) in text.cell.iter().enumerate() {
                let mut table = cell.get_ref().clone();
                let label = match table.remove("name") {
                    Some(toml::Value::String(s)) => s,
                    Some(_) => {
                        return Err(fail(cell.span(), "[[cell]] name must be a string".into()));
                    }
                    None => format!("cell{i}"),
                };
                let mut pairs = Vec::new();
                flatten(&table, "", &mut pairs);
                let origin = format!("{} ([[cell]] {label})", at(cell.span()));
                origins.push(origin.clone());
                options.push(
                    pairs
                        .into_iter()
                        .map(|(key, value)| Assignment {
                            key,
                            value,
                            origin: origin.clone(),
                        })
                        .collect(),
                );
                values.push(file_safe(&label));
                labels.push(label);
            }
            dims.push(Choices {
                dimension: Dimension {
                    name: "cell".into(),
                    labels,
                    values,
                },
                options,
                origins,
            });
        }
        for axis in &text.axis {
            let span = axis.span();
            let axis = axis.get_ref();
            let keys: Vec<String> = match (&axis.key, &axis.keys) {
                (Some(k), None) => vec![k.clone()],
                (None, Some(ks)) if !ks.is_empty() => ks.clone(),
                _ => {
                    return Err(fail(
                        span,
                        "an [[axis]] needs `key = \"...\"` or `keys = [...]` (one of them, not empty)".into(),
                    ));
                }
            };
            if axis.values.is_empty() {
                return Err(fail(span, "an [[axis]] needs at least one value".into()));
            }
            let name = axis.name.clone().unwrap_or_else(|| {
                keys.iter()
                    .map(|k| k.rsplit('.').next().unwrap_or(k).to_string())
                    .collect::<Vec<_>>()
                    .join("+")
            });
            // A dimension's name is a column of the tables: two alike collide.
            if name == "seed" || dims.iter().any(|d| d.dimension.name == name) {
                return Err(fail(
                    span,
                    format!(
                        "axis name `{name}` is already used (by an earlier axis, the [[cell]] list, or the seeds' column): give each [[axis]] a `name` of its own"
                    ),
                ));
            }
            if let Some(labels) = &axis.labels
                && labels.len() != axis.values.len()
            {
                return Err(fail(
                    span,
                    format!(
                        "axis `{name}` has {} values and {} labels: give one label per value",
                        axis.values.len(),
                        labels.len()
                    ),
                ));
            }
            let mut labels = Vec::new();
            let mut values = Vec::new();
            let mut options = Vec::new();
            let mut origins = Vec::new();
            for (i, value) in axis.values.iter().enumerate() {
                let origin = format!("{} (axis `{name}`, value {})", at(value.span()), i + 1);
                origins.push(origin.clone());
                let v = value.get_ref();
                let per_key: Vec<toml::Value> = match v {
                    toml::Value::Array(a) if keys.len() > 1 && a.len() == keys.len() => a.clone(),
                    _ => vec![v.clone(); keys.len()],
                };
                options.push(
                    keys.iter()
                        .zip(per_key)
                        .map(|(key, value)| Assignment {
                            key: key.clone(),
                            value,
                            origin: origin.clone(),
                        })
                        .collect(),
                );
                let label = match &axis.labels {
                    Some(l) => l[i].clone(),
                    None => value_label(v),
                };
                labels.push(label);
                values.push(value_label(v));
            }
            dims.push(Choices {
                dimension: Dimension {
                    name,
                    labels,
                    values,
                },
                options,
                origins,
            });
        }
        // No `seeds`: the base experiment's seed. An empty list is a mistake, not that.
        let seeds: Vec<(u64, String)> = match &text.seeds {
            None => vec![(
                base.file.seed,
                format!("{} (the base experiment's seed)", source.name),
            )],
            Some(list) if list.get_ref().is_empty() => {
                return Err(fail(
                    list.span(),
                    "seeds = [] runs nothing: give at least one master seed, or leave `seeds` out for the base experiment's seed".into(),
                ));
            }
            Some(list) => list
                .get_ref()
                .iter()
                .map(|s| (*s.get_ref(), format!("{} (seeds)", at(s.span()))))
                .collect(),
        };

        let points: usize = dims.iter().map(|d| d.options.len()).product();
        let total = points.saturating_mul(seeds.len());
        if total > MAX_CELLS {
            return Err(SimError::Experiment(format!(
                "{}: {total} cells is more than {MAX_CELLS}: split the sweep",
                source.name
            )));
        }
        let name = Path::new(&source.name)
            .file_stem()
            .map_or("sweep".into(), |s| file_safe(&s.to_string_lossy()));
        let mut cells = Vec::with_capacity(total);
        for p in 0..points {
            // The last dimension varies fastest.
            let mut point = vec![0; dims.len()];
            let mut rest = p;
            for (d, dim) in dims.iter().enumerate().rev() {
                point[d] = rest % dim.options.len();
                rest /= dim.options.len();
            }
            for (seed, seed_origin) in &seeds {
                let index = cells.len();
                let mut loaded = base.clone();
                for a in fixed.iter().chain(
                    dims.iter()
                        .zip(&point)
                        .flat_map(|(d, &i)| d.options[i].iter()),
                ) {
                    loaded.set(&a.key, a.value.clone(), &a.origin)?;
                }
                let seed_value = i64::try_from(*seed).map_err(|_| {
                    SimError::Experiment(format!(
                        "{seed_origin}: seed {seed} is more than {}",
                        i64::MAX
                    ))
                })?;
                loaded.set("seed", toml::Value::Integer(seed_value), seed_origin)?;
                let experiment = loaded.resolve()?;
                let mut slug: Vec<String> = dims
                    .iter()
                    .zip(&point)
                    .map(|(d, &i)| format!("{}={}", d.dimension.name, d.dimension.values[i]))
                    .collect();
                slug.push(format!("seed={seed}"));
                let mut slug = file_safe(&slug.join(","));
                slug.truncate(120);
                cells.push(Cell {
                    index,
                    name: format!("{index:04}-{slug}"),
                    point: point.clone(),
                    seed: *seed,
                    experiment_toml: experiment.to_toml(),
                    experiment,
                });
            }
        }
        refuse_colliding_cells(&cells, &dims, &seeds)?;
        refuse_shared_labels(&dims)?;
        let tasks = match &text.tasks {
            Some(t) if *t.get_ref() == 0 => {
                return Err(fail(t.span(), "tasks must be at least 1".into()));
            }
            Some(t) => (*t.get_ref() as usize).min(cells.len().max(1)),
            None => cells.len().max(1),
        };
        if text.slurm.cpus_per_task == Some(0) {
            return Err(SimError::Experiment(format!(
                "{}: slurm.cpus_per_task must be at least 1",
                source.name
            )));
        }
        Ok(Sweep {
            name,
            dimensions: dims.into_iter().map(|d| d.dimension).collect(),
            seeds: seeds.into_iter().map(|s| s.0).collect(),
            outputs: text.outputs.unwrap_or(Outputs::Summary),
            tasks,
            slurm: text.slurm,
            cells,
            source,
        })
    }
}

/// Refuses two cells that are the same experiment (resolved, seed included): a seed
/// given twice, an axis value or a `[[cell]]` written twice (`0.5` and `0.50`, `1` and
/// `1.0` alike), or a value with no effect. The message names the later one's line and
/// the earlier one's.
fn refuse_colliding_cells(
    cells: &[Cell],
    dims: &[Choices],
    seeds: &[(u64, String)],
) -> Result<(), SimError> {
    let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for cell in cells {
        let Some(&first) = seen.get(cell.experiment_toml.as_str()) else {
            seen.insert(&cell.experiment_toml, cell.index);
            continue;
        };
        let earlier = &cells[first];
        let differing: Vec<usize> = (0..dims.len())
            .filter(|&d| earlier.point[d] != cell.point[d])
            .collect();
        let message = match differing.as_slice() {
            [] => {
                let (seed, later) = &seeds[cell.index % seeds.len()];
                let (_, before) = &seeds[first % seeds.len()];
                format!(
                    "{later}: seed {seed} is given twice (also {before}): each seed must be different, or two cells are the same run"
                )
            }
            [d] => {
                let (d, (i, j)) = (*d, (earlier.point[*d], cell.point[*d]));
                format!(
                    "{}: `{}` makes the same cells as {} (`{}`): each value must give a different experiment (a value written twice, e.g. 0.5 and 0.50, or one with no effect)",
                    dims[d].origins[j],
                    dims[d].dimension.values[j],
                    dims[d].origins[i],
                    dims[d].dimension.values[i]
                )
            }
            many => format!(
                "{}: cell {} is the same experiment as cell {} (they differ only in {}, which cancel out): each cell must be a different experiment",
                dims[many[many.len() - 1]].origins[cell.point[many[many.len() - 1]]],
                cell.name,
                earlier.name,
                many.iter()
                    .map(|&d| format!("`{}`", dims[d].dimension.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        return Err(SimError::Experiment(message));
    }
    Ok(())
}

/// Refuses two values of a dimension with one label: their rows of the tables could not
/// be told apart.
fn refuse_shared_labels(dims: &[Choices]) -> Result<(), SimError> {
    for dim in dims {
        let labels = &dim.dimension.labels;
        for (j, label) in labels.iter().enumerate() {
            if let Some(i) = labels[..j].iter().position(|l| l == label) {
                return Err(SimError::Experiment(format!(
                    "{}: label `{label}` is also that of {}: each value of `{}` needs a label of its own",
                    dim.origins[j], dim.origins[i], dim.dimension.name
                )));
            }
        }
    }
    Ok(())
}
