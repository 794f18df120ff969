//! Typed option values: the clap value parsers of the options written as comma-separated lists,
//! so that the handlers receive numbers, shapes and names instead of text.
//!
//! A value these parsers refuse is reported like every other error of the command
//! (`quatflux: error: …`, exit status 1, see [`invalid_value`]); clap's own usage errors keep
//! clap's format and exit status 2.

use anyhow::{Context, Result, bail};

/// A value one of these parsers refused, with the message the user sees.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InvalidValue(pub String);

impl From<anyhow::Error> for InvalidValue {
    fn from(e: anyhow::Error) -> InvalidValue {
        InvalidValue(format!("{e:#}"))
    }
}

/// The message of a clap error raised by one of these parsers, or `None` for clap's own errors.
pub fn invalid_value(e: &clap::Error) -> Option<String> {
    if e.kind() != clap::error::ErrorKind::ValueValidation {
        return None;
    }
    let source = std::error::Error::source(e)?;
    source.downcast_ref::<InvalidValue>().map(|v| v.0.clone())
}

/// A comma-separated list held as one option value (a clap `Vec` field would instead take the
/// option once per item).
#[derive(Clone, Debug, PartialEq)]
pub struct List<T>(pub Vec<T>);

impl<T> std::ops::Deref for List<T> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        &self.0
    }
}

/// `N` finite numbers, comma-separated; `what` names the option in the errors.
fn numbers<const N: usize>(what: &str, text: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!("{what} needs {N} comma-separated numbers, got {text:?}");
    }
    let mut out = [0.0f64; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p
            .parse()
            .with_context(|| format!("{what}: {p:?} is not a number"))?;
        if !o.is_finite() {
            bail!("{what}: {p:?} is not a finite number");
        }
    }
    Ok(out)
}

/// Parses `--initial`: a quaternion in the file order of `--scalar-first`, with a norm above 0.
pub fn parse_initial(text: &str) -> Result<[f64; 4], InvalidValue> {
    let q = numbers::<4>("--initial", text)?;
    if q.iter().map(|x| x * x).sum::<f64>() < f64::MIN_POSITIVE {
        return Err(InvalidValue(format!(
            "--initial {text}: has zero norm and names no rotation"
        )));
    }
    Ok(q)
}

/// Parses `--v0`: a velocity, x,y,z.
pub fn parse_v0(text: &str) -> Result<[f64; 3], InvalidValue> {
    Ok(numbers::<3>("--v0", text)?)
}

/// Parses `--p0`: a position, x,y,z.
pub fn parse_p0(text: &str) -> Result<[f64; 3], InvalidValue> {
    Ok(numbers::<3>("--p0", text)?)
}

/// Parses `--shape` (`-1,3`, `1000,4`, `-1,8,4`): the row count (-1: all) then the row's
/// dimensions.
pub fn parse_shape(text: &str) -> Result<List<i64>, InvalidValue> {
    let dims: Vec<i64> = text
        .split(',')
        .map(|d| d.trim().parse::<i64>())
        .collect::<Result<_, _>>()
        .with_context(|| {
            format!("--shape {text:?}: expected comma-separated integers, e.g. -1,3")
        })?;
    if dims.len() < 2 || dims[0] < -1 || dims[1..].iter().any(|&d| d <= 0) {
        return Err(InvalidValue(format!(
            "--shape {text:?}: expected the row count (or -1 for all) then the row's dimensions, e.g. -1,3 or -1,8,4"
        )));
    }
    Ok(List(dims))
}

/// Parses `--delimiter`: `,` `;` or tab (`tab` or `\t`).
pub fn parse_delimiter(text: &str) -> Result<u8, InvalidValue> {
    match text {
        "," => Ok(b','),
        ";" => Ok(b';'),
        "\t" | "tab" | "\\t" => Ok(b'\t'),
        _ => Err(InvalidValue(format!(
            "--delimiter {text:?}: expected , or ; or tab"
        ))),
    }
}

/// Parses `--columns`: NAME=HEADER pairs, empty items ignored (the default is none).
pub fn parse_columns(text: &str) -> Result<List<(String, String)>, InvalidValue> {
    let mut pairs = Vec::new();
    for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let Some((name, header)) = pair.split_once('=') else {
            return Err(InvalidValue(format!(
                "--columns: {pair:?} is not NAME=HEADER (e.g. gx=GyroX)"
            )));
        };
        pairs.push((name.trim().to_string(), header.trim().to_string()));
    }
    Ok(List(pairs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_of_numbers_parse_or_say_why_not() {
        assert_eq!(parse_initial(" 1, 0 ,0,0").unwrap(), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(parse_v0("-0.3,0,1").unwrap(), [-0.3, 0.0, 1.0]);
        let e = |r: Result<[f64; 4], InvalidValue>| r.unwrap_err().to_string();
        assert_eq!(
            e(parse_initial("1,2,3")),
            "--initial needs 4 comma-separated numbers, got \"1,2,3\""
        );
        assert_eq!(
            e(parse_initial("a,b,c,d")),
            "--initial: \"a\" is not a number: invalid float literal"
        );
        assert_eq!(
            e(parse_initial("1,0,0,inf")),
            "--initial: \"inf\" is not a finite number"
        );
        assert_eq!(
            e(parse_initial("0,0,0,0")),
            "--initial 0,0,0,0: has zero norm and names no rotation"
        );
        assert_eq!(
            parse_p0("1,x,2").unwrap_err().to_string(),
            "--p0: \"x\" is not a number: invalid float literal"
        );
    }

    #[test]
    fn shapes_and_column_names_parse_or_say_why_not() {
        assert_eq!(parse_shape("-1, 8,4").unwrap().0, vec![-1, 8, 4]);
        for bad in ["5", "-2,3", "-1,0", "x"] {
            assert!(
                parse_shape(bad)
                    .unwrap_err()
                    .to_string()
                    .starts_with("--shape")
            );
        }
        assert_eq!(
            parse_columns(" gx = GyroX , ,ax=AccX").unwrap().0,
            vec![
                ("gx".to_string(), "GyroX".to_string()),
                ("ax".to_string(), "AccX".to_string())
            ]
        );
        assert!(parse_columns("").unwrap().is_empty());
        assert_eq!(parse_delimiter(";").unwrap(), b';');
        assert_eq!(parse_delimiter("tab").unwrap(), b'\t');
        assert_eq!(parse_delimiter("\\t").unwrap(), b'\t');
        assert_eq!(
            parse_delimiter("|").unwrap_err().to_string(),
            "--delimiter \"|\": expected , or ; or tab"
        );
        assert_eq!(
            parse_columns("gxGyroX").unwrap_err().to_string(),
            "--columns: \"gxGyroX\" is not NAME=HEADER (e.g. gx=GyroX)"
        );
    }
}
