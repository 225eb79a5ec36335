//! Reading `results.csv` as the master writes it: a header `time,inst.var,...`
//! then one row of numbers per sample (String columns are RFC 4180 quoted
//! fields, `"a ""b"", c"`: read as NaN, as they are no numbers; a String with
//! a line break makes its row unreadable, and it is dropped).
//!
//! The reader is tolerant because it must also read the results of a failed run:
//! a last line without its newline (the writer stopped mid-line) is dropped, a
//! row with the wrong number of fields is dropped, a field that does not parse
//! becomes NaN, and rows whose `time` is not finite are dropped. Every such
//! repair is recorded in [`Table::warnings`] so the report can say so.
//!
//! Architecture invariant: never panics on any input bytes; reads, never writes.

use crate::ReportError;
use std::collections::HashMap;
use std::path::Path;

/// Columns of a results file, stored column-major.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names in file order (`time` first).
    pub names: Vec<String>,
    /// `columns[j][i]`: value of column j in row i (NaN where unreadable).
    pub columns: Vec<Vec<f64>>,
    index: HashMap<String, usize>,
    /// What was repaired while reading (dropped rows, unparsable fields).
    pub warnings: Vec<String>,
}

/// The fields of one CSV line per RFC 4180, each with whether it was quoted
/// (`a,"b ""c"", d"` -> `a`, `b "c", d`); an unterminated quote runs to the end.
pub fn csv_fields(line: &str) -> Vec<(String, bool)> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        let mut field = String::new();
        let quoted = chars.peek() == Some(&'"');
        if quoted {
            chars.next();
            while let Some(c) = chars.next() {
                if c != '"' {
                    field.push(c);
                } else if chars.peek() == Some(&'"') {
                    chars.next();
                    field.push('"');
                } else {
                    break;
                }
            }
        }
        // Up to the next comma (after a quoted field, what follows its closing quote is dropped).
        let mut more = false;
        for c in chars.by_ref() {
            if c == ',' {
                more = true;
                break;
            }
            if !quoted {
                field.push(c);
            }
        }
        fields.push((field, quoted));
        if !more {
            return fields;
        }
    }
}

impl Table {
    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<Table, ReportError> {
        let bytes = std::fs::read(path).map_err(|source| ReportError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8_lossy(&bytes);
        Table::parse(&text).map_err(|message| ReportError::Csv {
            path: path.to_path_buf(),
            message,
        })
    }

    /// Parses CSV text (see the module docs for the repairs it makes).
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut lines = text.split('\n').enumerate().peekable();
        let header = loop {
            match lines.next() {
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((_, l)) => break l,
                None => return Err("empty file: no header line".into()),
            }
        };
        let names: Vec<String> = csv_fields(header.trim_end_matches('\r'))
            .into_iter()
            .map(|(s, _)| s.trim().to_string())
            .collect();
        if names.first().map(String::as_str) != Some("time") {
            return Err(format!(
                "first column is `{}`, expected `time`",
                names.first().cloned().unwrap_or_default()
            ));
        }
        let ncol = names.len();
        let mut columns = vec![Vec::new(); ncol];
        let mut warnings = Vec::new();
        let complete_last = text.ends_with('\n');
        let (mut bad_width, mut bad_field, mut bad_time) = (0usize, 0usize, 0usize);
        let mut first_bad_line = None;
        while let Some((no, line)) = lines.next() {
            let is_last = lines.peek().is_none();
            let line = line.trim_end_matches('\r');
            if line.trim().is_empty() {
                continue;
            }
            if is_last && !complete_last {
                warnings.push(format!("results.csv: last line {} is incomplete (no newline: the run stopped while writing it) and was dropped", no + 1));
                break;
            }
            let fields = csv_fields(line);
            if fields.len() != ncol {
                bad_width += 1;
                first_bad_line.get_or_insert(no + 1);
                continue;
            }
            let mut row = Vec::with_capacity(ncol);
            for (f, quoted) in &fields {
                match f.trim().parse::<f64>() {
                    Ok(v) if !quoted => row.push(v),
                    // A quoted field is a String value: no number, and no repair either.
                    _ if *quoted => row.push(f64::NAN),
                    _ => {
                        bad_field += 1;
                        row.push(f64::NAN);
                    }
                }
            }
            if !row[0].is_finite() {
                bad_time += 1;
                continue;
            }
            for (c, v) in columns.iter_mut().zip(row) {
                c.push(v);
            }
        }
        if bad_width > 0 {
            warnings.push(format!(
                "results.csv: {bad_width} row(s) with a wrong number of fields dropped (first at line {})",
                first_bad_line.unwrap_or(0)
            ));
        }
        if bad_field > 0 {
            warnings.push(format!(
                "results.csv: {bad_field} field(s) could not be read as numbers (taken as NaN)"
            ));
        }
        if bad_time > 0 {
            warnings.push(format!(
                "results.csv: {bad_time} row(s) with a non-finite time dropped"
            ));
        }
        let index = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        Ok(Table {
            names,
            columns,
            index,
            warnings,
        })
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The column called `name`, if present.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.index.get(name).map(|&i| self.columns[i].as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_split_per_rfc_4180() {
        let f = csv_fields(r#"1,"a ""b"", c",,"",2.5"#);
        let want: Vec<(String, bool)> = [("1", false), ("a \"b\", c", true), ("", false), ("", true), ("2.5", false)]
            .iter()
            .map(|&(s, q)| (s.to_string(), q))
            .collect();
        assert_eq!(f, want);
        let t = Table::parse("time,u.s,u.x\n0,\"p, q\",1\n").unwrap();
        assert!(t.columns[1][0].is_nan() && t.columns[2][0] == 1.0 && t.warnings.is_empty());
    }

    // Expected values: the literal text of the CSV in each test.
    #[test]
    fn parses_and_repairs() {
        let t = Table::parse("time,a.x,a.y\n0,1,2\n0.1,NaN,3\n0.2,oops,4\n0.3,5\n0.4,6,7").unwrap();
        assert_eq!(t.rows(), 3);
        assert_eq!(t.col("a.y").unwrap(), &[2.0, 3.0, 4.0]);
        assert!(t.col("a.x").unwrap()[1].is_nan());
        assert!(t.col("a.x").unwrap()[2].is_nan());
        assert!(t.col("nope").is_none());
        assert_eq!(t.warnings.len(), 3, "{:?}", t.warnings);
    }

    #[test]
    fn rejects_missing_time() {
        assert!(Table::parse("").is_err());
        assert!(Table::parse("x,y\n1,2\n").is_err());
    }
}
