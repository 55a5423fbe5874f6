//! CSV tables: a header line and rows of numbers, written in full precision.

use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `rows` under `header` to `path` (commas, `\n`, numbers as Rust prints `f64`).
pub fn write_table<I>(path: &Path, header: &[&str], rows: I) -> std::io::Result<()>
where
    I: IntoIterator<Item = Vec<f64>>,
{
    let mut w = BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "{}", header.join(","))?;
    for row in rows {
        let cells: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        writeln!(w, "{}", cells.join(","))?;
    }
    w.flush()
}

/// Reads a table written by [`write_table`]: the header and the rows.
pub fn read_table(path: &Path) -> std::io::Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_string)
        .collect();
    let bad = |l: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, format!("row '{l}'"));
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|c| c.trim().parse::<f64>().map_err(|_| bad(l)))
                .collect()
        })
        .collect::<Result<_, _>>()?;
    Ok((header, rows))
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_trip() {
        let p = std::env::temp_dir().join(format!("td-csv-{}.csv", std::process::id()));
        super::write_table(&p, &["a", "b"], vec![vec![1.0, 2.5e-9], vec![-3.0, 0.1]]).unwrap();
        let (h, r) = super::read_table(&p).unwrap();
        assert_eq!(h, ["a", "b"]);
        assert_eq!(r, vec![vec![1.0, 2.5e-9], vec![-3.0, 0.1]]);
        let _ = std::fs::remove_file(p);
    }
}
