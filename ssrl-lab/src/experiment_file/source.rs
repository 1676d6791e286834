//! Where an experiment file comes from ([`Source`]: a path or the built-in paper's)
//! and the file with the overrides of its keys applied ([`Loaded`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::input::{EXPERIMENT_FILE_LIMIT, read_text_limited};

use super::{Experiment, ExperimentFile, Invalid, OPTIONAL_KEYS, PAPER_TOML, PAPER_TOML_NAME};

/// A text file and its name, for messages that quote a line.
#[derive(Clone, Debug)]
pub struct Source {
    /// How messages name it (a path, or [`PAPER_TOML_NAME`]).
    pub name: String,
    /// Its text.
    pub text: String,
}

impl Source {
    /// Reads `path`, at most [`EXPERIMENT_FILE_LIMIT`] bytes of it.
    pub fn read(path: &Path) -> Result<Source, SimError> {
        let text = read_text_limited(path, EXPERIMENT_FILE_LIMIT)?;
        Ok(Source {
            name: path.display().to_string(),
            text,
        })
    }

    /// The 1-based line and column of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, column)
    }

    /// `name line L, column C: message`, then the line quoted with a caret.
    pub fn at(&self, span: std::ops::Range<usize>, message: &str) -> String {
        let (line, column) = self.line_col(span.start);
        let text = self.text.lines().nth(line - 1).unwrap_or("");
        let width = self.text[span.start.min(self.text.len())..span.end.min(self.text.len())]
            .lines()
            .next()
            .map_or(1, |s| s.chars().count().max(1));
        let gutter = " ".repeat(line.to_string().len());
        format!(
            "{} line {line}, column {column}: {message}\n{gutter} |\n{line} | {text}\n{gutter} | {}{}",
            self.name,
            " ".repeat(column - 1),
            "^".repeat(width)
        )
    }

    /// A TOML error from this file, with the key and its line when it has a span.
    pub fn toml_error(&self, e: &toml::de::Error) -> String {
        match e.span() {
            Some(span) => {
                let message = match self.key_at(span.start) {
                    Some(key) => format!("{key}: {}", e.message()),
                    None => e.message().to_string(),
                };
                self.at(span, &message)
            }
            None => format!("{}: {}", self.name, e.message()),
        }
    }

    /// The dotted key whose name or value covers byte `offset`, the innermost one.
    pub fn key_at(&self, offset: usize) -> Option<String> {
        fn walk(table: &toml::de::DeTable<'_>, prefix: &str, offset: usize) -> Option<String> {
            for (key, value) in table.iter() {
                let name = if prefix.is_empty() {
                    key.get_ref().to_string()
                } else {
                    format!("{prefix}.{}", key.get_ref())
                };
                let inside = |r: std::ops::Range<usize>| {
                    r.start <= offset && offset < r.end.max(r.start + 1)
                };
                if let Some(t) = value.get_ref().as_table()
                    && let Some(deeper) = walk(t, &name, offset)
                {
                    return Some(deeper);
                }
                if inside(key.span()) || (!value.get_ref().is_table() && inside(value.span())) {
                    return Some(name);
                }
            }
            None
        }
        let root = toml::de::DeTable::parse(&self.text).ok()?;
        walk(root.get_ref(), "", offset)
    }

    /// The span of the value of the dotted `key` in this TOML file, if it is there.
    pub fn span_of(&self, key: &str) -> Option<std::ops::Range<usize>> {
        let root = toml::de::DeTable::parse(&self.text).ok()?;
        let mut parts = key.split('.');
        let first = parts.next()?;
        let mut value = root.get_ref().get(first)?;
        for part in parts {
            value = value.get_ref().as_table()?.get(part)?;
        }
        Some(value.span())
    }
}

/// An experiment file read and parsed, with the overrides applied to it so far.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The file's keys with the overrides.
    pub file: ExperimentFile,
    /// The file it came from.
    pub source: Source,
    /// For each overridden key, where its value came from (a flag, a sweep entry).
    pub overrides: BTreeMap<String, String>,
    /// The folder a relative path in the file (`learner.start`) is taken from: the
    /// file's own (`None`: the working directory, as for the built-in file).
    pub dir: Option<PathBuf>,
}

impl Loaded {
    /// The built-in default: the repo's `experiments/paper.toml`.
    pub fn builtin() -> Loaded {
        Loaded::from_str(PAPER_TOML_NAME, PAPER_TOML).expect("experiments/paper.toml parses")
    }

    /// Reads and parses the experiment file at `path`.
    pub fn read(path: &Path) -> Result<Loaded, SimError> {
        let source = Source::read(path)?;
        Ok(Loaded {
            dir: path.parent().map(Path::to_path_buf),
            ..Loaded::parse(source)?
        })
    }

    /// `read`, or the built-in default for `None`.
    pub fn read_or_builtin(path: Option<&Path>) -> Result<Loaded, SimError> {
        match path {
            Some(p) => Loaded::read(p),
            None => Ok(Loaded::builtin()),
        }
    }

    /// Parses `text`, named `name` in messages.
    #[allow(clippy::should_implement_trait)] // two arguments: not FromStr
    pub fn from_str(name: &str, text: &str) -> Result<Loaded, SimError> {
        Loaded::parse(Source {
            name: name.to_string(),
            text: text.to_string(),
        })
    }

    fn parse(source: Source) -> Result<Loaded, SimError> {
        let file: ExperimentFile = toml::from_str(&source.text)
            .map_err(|e| SimError::Experiment(source.toml_error(&e)))?;
        Ok(Loaded {
            file,
            source,
            overrides: BTreeMap::new(),
            dir: None,
        })
    }

    /// Sets the dotted `key` (`learner.eta_mu`, `trials`, `arena.lights`) to `value`,
    /// as if the file said so; `origin` names where the value came from in messages.
    /// An unknown key or a value of the wrong type is refused and nothing changes.
    pub fn set(&mut self, key: &str, value: toml::Value, origin: &str) -> Result<(), SimError> {
        let fail = |message: String| SimError::Experiment(format!("{origin}: {message}"));
        let mut root = toml::Table::try_from(&self.file)
            .map_err(|e| fail(format!("cannot represent the experiment: {e}")))?;
        let parts: Vec<&str> = key.split('.').collect();
        let (last, path) = parts
            .split_last()
            .ok_or_else(|| fail("an empty key".into()))?;
        if parts[0] == "condition" {
            condition_table(&mut root, &parts).map_err(fail)?;
        }
        let mut table = &mut root;
        for (i, part) in path.iter().enumerate() {
            match table.get_mut(*part).and_then(|v| v.as_table_mut()) {
                Some(t) => table = t,
                None => return Err(fail(unknown_key(&parts[..=i].join(".")))),
            }
        }
        let optional = OPTIONAL_KEYS.contains(&key) || parts[0] == "condition";
        if (!optional && !table.contains_key(*last))
            || table.get(*last).is_some_and(|v| v.is_table())
        {
            let known: Vec<String> = table
                .iter()
                .filter(|(_, v)| !v.is_table())
                .map(|(k, _)| k.clone())
                .collect();
            return Err(fail(format!(
                "{} (keys here: {})",
                unknown_key(key),
                known.join(", ")
            )));
        }
        table.insert((*last).to_string(), value);
        let file: ExperimentFile = toml::Value::Table(root)
            .try_into()
            .map_err(|e: toml::de::Error| fail(format!("{key}: {}", e.message())))?;
        self.file = file;
        self.overrides.insert(key.to_string(), origin.to_string());
        Ok(())
    }

    /// Checks every key and builds the experiment. A value out of range is refused
    /// naming its key and where it came from: the file's line, the override, or the
    /// default it has when neither gave it.
    /// A relative `learner.start` is taken from the file's folder, or from the working
    /// directory when an override set it.
    pub fn resolve(&self) -> Result<Experiment, SimError> {
        let dir = match &self.dir {
            Some(dir) if !self.overrides.contains_key("learner.start") => dir.as_path(),
            _ => Path::new(""),
        };
        self.file
            .resolve_in(dir)
            .map_err(|e| SimError::Experiment(self.explain(&e)))
    }

    /// Where `e`'s key got its value, and what is wrong with it.
    pub fn explain(&self, e: &Invalid) -> String {
        if e.key.is_empty() {
            return format!("{}: {}", self.source.name, e.message);
        }
        let value = self.value_text(e.key);
        let message = format!("{} = {value}: {}", e.key, e.message);
        if let Some(origin) = self.overrides.get(e.key) {
            return format!("{origin}: {message}");
        }
        match self.source.span_of(e.key) {
            Some(span) => self.source.at(span, &message),
            None => format!(
                "{}: {message} ({} is not in the file: this is its default, from experiments/paper.toml)",
                self.source.name, e.key
            ),
        }
    }

    fn value_text(&self, key: &str) -> String {
        let Ok(root) = toml::Value::try_from(&self.file) else {
            return "?".into();
        };
        let mut value = &root;
        for part in key.split('.') {
            match value.get(part) {
                Some(v) => value = v,
                None => return "?".into(),
            }
        }
        value.to_string()
    }
}

/// Makes room in `root` for `condition.<name>.<key>` (the `[condition.<name>]` table a
/// file may leave out), or says why the key is not one.
fn condition_table(root: &mut toml::Table, parts: &[&str]) -> Result<(), String> {
    let &[_, name, _key] = parts else {
        return Err(format!(
            "{}: a condition's parameter is condition.<name>.<key>, e.g. condition.reinforce.eta_mu",
            unknown_key(&parts.join("."))
        ));
    };
    if crate::conditions::by_name(name).is_none() {
        return Err(format!(
            "{}: unknown condition `{name}` (known: {})",
            unknown_key(&parts.join(".")),
            crate::conditions::names().join(", ")
        ));
    }
    // An unknown key is refused by the section's own fields (serde), listing them.
    let conditions = root
        .entry("condition")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(t) = conditions.as_table_mut() {
        t.entry(name)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    }
    Ok(())
}

fn unknown_key(key: &str) -> String {
    format!("unknown key `{key}`")
}

/// Parses a command-line value as TOML (`0.25`, `[0.2, 0.5]`, `"east"`); a bare word
/// that is not TOML is taken as a string (`east`).
pub fn parse_value(text: &str) -> toml::Value {
    let document = format!("v = {text}");
    match toml::from_str::<toml::Table>(&document) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}
