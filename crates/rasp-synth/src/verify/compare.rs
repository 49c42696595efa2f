//! Comparing what a file says with what the model gives, and reading
//! the files' scalars, each failure as one sentence.

use super::Step;
use num_traits::One;
use rasp_poly::{Q, q_parse};
use serde_json::Value;

pub(super) fn same(what: &str, file: &Value, model: &Value) -> Step<()> {
    match where_differs(file, model) {
        None => Ok(()),
        Some(at) => {
            let (f, m) = (file.to_string(), model.to_string());
            let shown = if f.len() + m.len() <= 160 {
                format!(" ({f} in the file, {m} from the model)")
            } else {
                String::new()
            };
            Err(format!(
                "{what} in the file differs from the one recomputed from the model{at}{shown}"
            ))
        }
    }
}

/// Where two JSON values first differ, as ` at a.b[2]` (empty at the top).
fn where_differs(a: &Value, b: &Value) -> Option<String> {
    diff_path(a, b).map(|p| {
        if p.is_empty() {
            p
        } else {
            format!(" at {}", p.trim_start_matches('.'))
        }
    })
}

fn diff_path(a: &Value, b: &Value) -> Option<String> {
    if a == b {
        return None;
    }
    let inner = match (a, b) {
        (Value::Object(x), Value::Object(y)) => x
            .iter()
            .find_map(|(k, v)| {
                let w = y.get(k).unwrap_or(&Value::Null);
                diff_path(v, w).map(|p| format!(".{k}{p}"))
            })
            .or_else(|| {
                y.keys()
                    .find(|k| !x.contains_key(*k))
                    .map(|k| format!(".{k}"))
            }),
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (v, w))| diff_path(v, w).map(|p| format!("[{i}]{p}"))),
        _ => None,
    };
    Some(inner.unwrap_or_default())
}

fn clip(v: &Value) -> String {
    let s = v.to_string();
    match s.char_indices().nth(80) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s,
    }
}

pub(super) fn json(name: &str, text: &str) -> Step<Value> {
    serde_json::from_str(text).map_err(|e| format!("{name} is not valid JSON: {e}"))
}

pub(super) fn rational(v: &Value, what: &str) -> Step<Q> {
    v.as_str()
        .and_then(q_parse)
        .ok_or_else(|| format!("{what} is not a rational number: {}", clip(v)))
}

/// One significant digit times a power of ten: the rule that picks `lambda`
/// and `eps` below the solver's optimum.
pub(super) fn is_round(q: &Q) -> bool {
    let ten = Q::from_integer(10.into());
    (-40..40).any(|k: i32| {
        let unit = if k >= 0 {
            num_traits::pow(ten.clone(), k as usize)
        } else {
            Q::one() / num_traits::pow(ten.clone(), (-k) as usize)
        };
        let d = q / unit;
        d.is_integer() && d >= Q::one() && d <= Q::from_integer(9.into())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_numbers_are_one_digit_times_a_power_of_ten() {
        let q = |s| q_parse(s).unwrap();
        assert!(is_round(&q("1/50000")) && is_round(&q("3/10")) && is_round(&q("20")));
        assert!(!is_round(&q("1/3")) && !is_round(&q("11")) && !is_round(&q("0")));
    }
}
