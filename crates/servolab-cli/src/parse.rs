//! Parsers for command-line values: number lists and `name=value` parameters.

/// A list of numbers given as one argument (`1,0.4,0`).
#[derive(Debug, Clone, PartialEq)]
pub struct NumberList(pub Vec<f64>);

/// Parses `1,0.4,0` (commas and/or spaces) into a [`NumberList`].
pub fn number_list(text: &str) -> Result<NumberList, String> {
    numbers(text).map(NumberList)
}

fn numbers(text: &str) -> Result<Vec<f64>, String> {
    let items: Vec<&str> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect();
    if items.is_empty() {
        return Err("expected a comma-separated list of numbers, e.g. 1,0.4,0".into());
    }
    items
        .iter()
        .map(|s| {
            let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("'{s}' is not a finite number"))
            }
        })
        .collect()
}

/// Parses `name=value`.
pub fn parameter(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("'{text}' is not of the form name=value (e.g. a=-0.6)"))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("'{text}' has no parameter name"));
    }
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", value.trim()))?;
    if !v.is_finite() {
        return Err(format!("parameter {name} must be finite"));
    }
    Ok((name.to_string(), v))
}

/// Parses `1..6` (both included) or `4` into (low, high); the library checks the values.
pub fn order_range(text: &str) -> Result<(usize, usize), String> {
    let whole = |s: &str| {
        s.trim()
            .parse::<usize>()
            .map_err(|_| format!("'{}' is not a whole number", s.trim()))
    };
    match text.split_once("..") {
        Some((lo, hi)) => Ok((whole(lo)?, whole(hi.trim_start_matches('='))?)),
        None => whole(text).map(|n| (n, n)),
    }
}

/// Parses `START..END` (END excluded) into (start, end).
pub fn sample_range(text: &str) -> Result<(usize, usize), String> {
    let (lo, hi) = text
        .split_once("..")
        .ok_or_else(|| format!("'{text}' is not of the form START..END (e.g. 0..250)"))?;
    let whole = |s: &str| {
        s.trim()
            .parse::<usize>()
            .map_err(|_| format!("'{}' is not a whole number", s.trim()))
    };
    let (start, end) = (whole(lo)?, whole(hi)?);
    if start >= end {
        return Err(format!(
            "the range {start}..{end} is empty; START must be below END"
        ));
    }
    Ok((start, end))
}

/// Parses a variable map `seed=file,…` (e.g. `ub=u1,yb=y1,tb=time`).
pub fn variable_map(text: &str) -> Result<servolab::data::VariableMap, String> {
    servolab::data::VariableMap::parse(text).map_err(|e| e.to_string())
}

/// Parses `name=min:max` (a tuner bound).
pub fn bound(text: &str) -> Result<(String, f64, f64), String> {
    let (name, range) = text
        .split_once('=')
        .ok_or_else(|| format!("'{text}' is not of the form name=min:max (e.g. a=-0.9:-0.3)"))?;
    let (lo, hi) = range
        .split_once(':')
        .ok_or_else(|| format!("'{range}' is not a range min:max (e.g. -0.9:-0.3)"))?;
    let number = |s: &str| -> Result<f64, String> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| format!("'{}' is not a number", s.trim()))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("bound {} must be finite", s.trim()))
        }
    };
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("'{text}' has no parameter name"));
    }
    Ok((name.to_string(), number(lo)?, number(hi)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_and_parameters() {
        assert_eq!(number_list("1,0.4,0").unwrap().0, vec![1.0, 0.4, 0.0]);
        assert_eq!(number_list("-1.5 2").unwrap().0, vec![-1.5, 2.0]);
        assert!(number_list("1,x").is_err());
        assert!(number_list("").is_err());
        assert!(number_list("nan").is_err());
        assert_eq!(parameter("a=-0.6").unwrap(), ("a".to_string(), -0.6));
        assert!(parameter("a").is_err());
        assert!(parameter("=1").is_err());
        assert!(parameter("a=inf").is_err());
        assert_eq!(order_range("1..6").unwrap(), (1, 6));
        assert_eq!(order_range("2..=4").unwrap(), (2, 4));
        assert_eq!(order_range("3").unwrap(), (3, 3));
        assert!(order_range("1..x").is_err());
        assert_eq!(sample_range("0..250").unwrap(), (0, 250));
        assert!(sample_range("5..5").is_err());
        assert_eq!(bound("a=-0.9:-0.3").unwrap(), ("a".to_string(), -0.9, -0.3));
        assert!(bound("a=-0.9").is_err());
        assert!(bound("a=x:1").is_err());
    }
}
