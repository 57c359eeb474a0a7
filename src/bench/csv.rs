//! `runs.csv` and `anytime.csv`: one row per run (every setting with every
//! result, as OMPL's benchmark logs), written and read back (`bench merge`).
//!
//! RFC 4180: comma separated, a field with a comma, quote or line break is
//! quoted, quotes doubled. Numbers are written in Rust's shortest round-trip
//! form, so a row read back and written again is the same bytes.

use std::path::Path;

use super::report::TaskClass;
use super::{AnytimeRow, BenchError, RunRecord, StopKind};
use crate::sampling::Strategy;

/// The columns of `runs.csv`, in order, with their meaning (documented in
/// `docs/benchmark.md`; a test keeps the two equal).
pub const RUN_COLUMNS: [(&str, &str); 21] = [
    ("instance", "index of the instance in the benchmark, from 0"),
    ("scenario", "scenario name, `bench-<seed>-<instance>`"),
    ("formula", "the LTL task"),
    (
        "instance_seed",
        "seed of the generator for this instance (`nngtl generate --count 1 --seed <instance_seed>` redraws it)",
    ),
    (
        "class",
        "`simple` or `complex` by the uniform strategy's iterations (`-` when uniform did not run)",
    ),
    (
        "strategy",
        "the strategy's name: `uniform`, `biased`, `nn`, an ablation arm, or a strategy a program registered",
    ),
    ("repeat", "repeat index, from 0 (`--repeats`)"),
    (
        "seed",
        "the planner's seed: the benchmark seed plus the repeat index",
    ),
    (
        "found",
        "whether a plan was found: a first feasible prefix and a suffix cycle (the paper's success)",
    ),
    (
        "valid",
        "whether the whole plan passes `nngtl check` (empty without a plan)",
    ),
    (
        "stop",
        "how the run ended: `found`, `budget` (iteration budget used up), `time-cap`, `total-iterations` (the run's iteration cap), `stopped` (an observer or a condition) or `error`",
    ),
    ("error", "the planner's message when no plan was found"),
    (
        "iterations",
        "n: prefix iterations to the first feasible prefix (or run, without one)",
    ),
    ("nodes", "m: prefix tree nodes then"),
    (
        "seconds",
        "planner seconds to the first feasible prefix (network time apart)",
    ),
    (
        "inference_seconds",
        "seconds spent running PathNet and StateNet for the prefix tree (nn); T = seconds + inference_seconds",
    ),
    ("length", "len: length of the first feasible prefix"),
    (
        "optimum",
        "the instance's optimal prefix length (`nngtl optimum`), empty when none",
    ),
    ("length_over_optimum", "length / optimum"),
    (
        "suffix_iterations",
        "iterations of the suffix tree to its first cycle",
    ),
    (
        "total_cost",
        "the plan's weighted cost (lambda * prefix + suffix)",
    ),
];

/// The columns of `anytime.csv`.
pub const ANYTIME_COLUMNS: [(&str, &str); 5] = [
    ("instance", "index of the instance, from 0"),
    ("strategy", "the strategy"),
    ("iteration", "prefix iterations run"),
    (
        "best_length",
        "the cheapest prefix found so far (empty: none yet)",
    ),
    (
        "best_over_optimum",
        "best_length / the instance's optimal prefix",
    ),
];

fn field(out: &mut String, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&s.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(s);
    }
}

/// Appends one CSV line of `fields` (quoted where needed) to `out`.
pub(crate) fn line(out: &mut String, fields: &[String]) {
    for (k, f) in fields.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        field(out, f);
    }
    out.push('\n');
}

fn header(cols: &[(&str, &str)]) -> Vec<String> {
    cols.iter().map(|c| c.0.to_string()).collect()
}

fn opt<T: ToString>(x: &Option<T>) -> String {
    x.as_ref().map(T::to_string).unwrap_or_default()
}

/// `runs.csv` of `rows`.
pub fn runs_csv(rows: &[RunRecord]) -> String {
    let mut out = String::new();
    line(&mut out, &header(&RUN_COLUMNS));
    for r in rows {
        line(
            &mut out,
            &[
                r.instance.to_string(),
                r.scenario.clone(),
                r.formula.clone(),
                r.instance_seed.to_string(),
                r.class.name().to_string(),
                r.strategy.name().to_string(),
                r.repeat.to_string(),
                r.seed.to_string(),
                r.found.to_string(),
                opt(&r.valid),
                r.stop.name().to_string(),
                r.error.clone().unwrap_or_default(),
                r.iterations.to_string(),
                r.nodes.to_string(),
                r.seconds.to_string(),
                r.inference_seconds.to_string(),
                r.length.to_string(),
                opt(&r.optimum),
                opt(&r.length_over_optimum),
                r.suffix_iterations.to_string(),
                r.total_cost.to_string(),
            ],
        );
    }
    out
}

/// `anytime.csv` of `rows`.
pub fn anytime_csv(rows: &[AnytimeRow]) -> String {
    let mut out = String::new();
    line(&mut out, &header(&ANYTIME_COLUMNS));
    for r in rows {
        line(
            &mut out,
            &[
                r.instance.to_string(),
                r.strategy.name().to_string(),
                r.iteration.to_string(),
                opt(&r.best_length),
                opt(&r.best_over_optimum),
            ],
        );
    }
    out
}

/// Splits CSV text into records of fields; `Err((line, message))`.
pub fn parse(text: &str) -> Result<Vec<Vec<String>>, (usize, String)> {
    let mut rows = Vec::new();
    let mut row = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut line_no = 1;
    let mut start_line = 1;
    let mut chars = text.chars().peekable();
    let mut at_field_start = true;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    cur.push('"');
                }
                '"' => {
                    quoted = false;
                    if !matches!(chars.peek(), None | Some(',') | Some('\n') | Some('\r')) {
                        return Err((line_no, "text after a closing quote".into()));
                    }
                }
                '\n' => {
                    line_no += 1;
                    cur.push(c);
                }
                _ => cur.push(c),
            }
            continue;
        }
        match c {
            '"' if at_field_start => {
                quoted = true;
                at_field_start = false;
            }
            '"' => return Err((line_no, "a quote inside an unquoted field".into())),
            ',' => {
                row.push(std::mem::take(&mut cur));
                at_field_start = true;
            }
            '\r' => {}
            '\n' => {
                row.push(std::mem::take(&mut cur));
                rows.push(std::mem::take(&mut row));
                line_no += 1;
                start_line = line_no;
                at_field_start = true;
            }
            _ => {
                cur.push(c);
                at_field_start = false;
            }
        }
    }
    if quoted {
        return Err((start_line, "a quoted field is not closed".into()));
    }
    if !cur.is_empty() || !row.is_empty() {
        row.push(cur);
        rows.push(row);
    }
    Ok(rows)
}

/// Reads the fields of one row by column name.
struct Row<'a> {
    path: &'a Path,
    line: usize,
    fields: &'a [String],
    cols: &'a [(&'a str, &'a str)],
}

impl Row<'_> {
    fn err(&self, message: String) -> BenchError {
        BenchError::Csv {
            path: self.path.to_path_buf(),
            line: self.line,
            message,
        }
    }

    fn raw(&self, name: &str) -> &str {
        let k = self.cols.iter().position(|c| c.0 == name).unwrap_or(0);
        self.fields.get(k).map_or("", String::as_str)
    }

    fn get<T: std::str::FromStr>(&self, name: &str) -> Result<T, BenchError> {
        let s = self.raw(name);
        s.parse()
            .map_err(|_| self.err(format!("column {name}: '{s}' is not a valid value")))
    }

    fn get_opt<T: std::str::FromStr>(&self, name: &str) -> Result<Option<T>, BenchError> {
        if self.raw(name).is_empty() {
            Ok(None)
        } else {
            self.get(name).map(Some)
        }
    }

    fn strategy(&self) -> Result<Strategy, BenchError> {
        Strategy::parse(self.raw("strategy")).map_err(|e| self.err(e.to_string()))
    }
}

/// The data rows of CSV `text` under the header `cols` (from `path`, for
/// messages), each with its line number.
pub(crate) fn rows_of<'a>(
    path: &'a Path,
    text: &str,
    cols: &'a [(&'a str, &'a str)],
) -> Result<Vec<(usize, Vec<String>)>, BenchError> {
    let rows = parse(text).map_err(|(line, message)| BenchError::Csv {
        path: path.to_path_buf(),
        line,
        message,
    })?;
    let mut it = rows.into_iter();
    let head = it.next().unwrap_or_default();
    if head != header(cols) {
        return Err(BenchError::Csv {
            path: path.to_path_buf(),
            line: 1,
            message: format!(
                "the header is not this version's columns ({})",
                header(cols).join(",")
            ),
        });
    }
    let mut out = Vec::new();
    for (k, r) in it.enumerate() {
        if r.len() != cols.len() {
            return Err(BenchError::Csv {
                path: path.to_path_buf(),
                line: k + 2,
                message: format!("{} fields, expected {}", r.len(), cols.len()),
            });
        }
        out.push((k + 2, r));
    }
    Ok(out)
}

/// Reads `runs.csv` text (from `path`, for messages).
pub fn read_runs(path: &Path, text: &str) -> Result<Vec<RunRecord>, BenchError> {
    let mut out = Vec::new();
    for (line, fields) in rows_of(path, text, &RUN_COLUMNS)? {
        let r = Row {
            path,
            line,
            fields: &fields,
            cols: &RUN_COLUMNS,
        };
        let class = TaskClass::parse(r.raw("class"))
            .ok_or_else(|| r.err(format!("column class: '{}' is not a class", r.raw("class"))))?;
        let stop = StopKind::parse(r.raw("stop"))
            .ok_or_else(|| r.err(format!("column stop: '{}' is not a stop", r.raw("stop"))))?;
        let error = r.raw("error");
        out.push(RunRecord {
            instance: r.get("instance")?,
            scenario: r.raw("scenario").to_string(),
            formula: r.raw("formula").to_string(),
            instance_seed: r.get("instance_seed")?,
            class,
            strategy: r.strategy()?,
            repeat: r.get("repeat")?,
            seed: r.get("seed")?,
            found: r.get("found")?,
            valid: r.get_opt("valid")?,
            stop,
            error: (!error.is_empty()).then(|| error.to_string()),
            iterations: r.get("iterations")?,
            nodes: r.get("nodes")?,
            seconds: r.get("seconds")?,
            inference_seconds: r.get("inference_seconds")?,
            length: r.get("length")?,
            optimum: r.get_opt("optimum")?,
            length_over_optimum: r.get_opt("length_over_optimum")?,
            suffix_iterations: r.get("suffix_iterations")?,
            total_cost: r.get("total_cost")?,
            plan: None,
        });
    }
    Ok(out)
}

/// Reads `anytime.csv` text.
pub fn read_anytime(path: &Path, text: &str) -> Result<Vec<AnytimeRow>, BenchError> {
    let mut out = Vec::new();
    for (line, fields) in rows_of(path, text, &ANYTIME_COLUMNS)? {
        let r = Row {
            path,
            line,
            fields: &fields,
            cols: &ANYTIME_COLUMNS,
        };
        out.push(AnytimeRow {
            instance: r.get("instance")?,
            strategy: r.strategy()?,
            iteration: r.get("iteration")?,
            best_length: r.get_opt("best_length")?,
            best_over_optimum: r.get_opt("best_over_optimum")?,
            seconds: None,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_round_trip() {
        let mut s = String::new();
        line(
            &mut s,
            &[
                "a,b".into(),
                "say \"x\"".into(),
                "".into(),
                "two\nlines".into(),
            ],
        );
        assert_eq!(s, "\"a,b\",\"say \"\"x\"\"\",,\"two\nlines\"\n");
        let rows = parse(&s).expect("parses");
        assert_eq!(rows, vec![vec!["a,b", "say \"x\"", "", "two\nlines"]]);
    }

    #[test]
    fn broken_csv_names_the_line() {
        let e = parse("a,b\n\"open\n").expect_err("unclosed quote");
        assert_eq!(e.0, 2);
        let e = parse("a,b\nx\"y,z\n").expect_err("stray quote");
        assert_eq!(e.0, 2);
    }
}
