//! Which fields of two JSON views of a message differ.

use serde_json::Value;

/// Up to `max` leaf paths where `a` and `b` differ, as `path: a → b`.
pub fn fields(a: &Value, b: &Value, max: usize) -> Vec<String> {
    let mut out = Vec::new();
    walk("", a, b, &mut out, max);
    if out.is_empty() {
        // Equal views of unequal bytes: a difference below what the view shows (the bits of
        // a NaN, a point of a cloud).
        out.push("the bytes differ where the fields shown are equal (NaN bits or points)".into());
    }
    out
}

fn walk(path: &str, a: &Value, b: &Value, out: &mut Vec<String>, max: usize) {
    if out.len() >= max || a == b {
        return;
    }
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, va) in x {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                walk(&p, va, y.get(k).unwrap_or(&Value::Null), out, max);
            }
            for (k, vb) in y.iter().filter(|(k, _)| !x.contains_key(*k)) {
                walk(&format!("{path}.{k}"), &Value::Null, vb, out, max);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (va, vb)) in x.iter().zip(y).enumerate() {
                walk(&format!("{path}[{i}]"), va, vb, out, max);
            }
        }
        _ => out.push(format!("{path}: {a} → {b}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn nested_differences_are_named_by_path_and_capped() {
        let a = json!({"header": {"seq": 1}, "table": [0.0, 1.0], "reason": "x"});
        let b = json!({"header": {"seq": 1}, "table": [0.0, 2.0], "reason": "y"});
        // In key order (serde_json's maps are sorted), each leaf once.
        assert_eq!(
            fields(&a, &b, 8),
            vec![
                "reason: \"x\" → \"y\"".to_string(),
                "table[1]: 1.0 → 2.0".to_string()
            ]
        );
        assert_eq!(fields(&a, &b, 1).len(), 1);
        assert_eq!(
            fields(&a, &a, 8).len(),
            1,
            "equal views still say the bytes differ"
        );
    }
}
