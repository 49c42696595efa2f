//! Hand-built certificates in one variable `x`: one that checks, and one
//! broken copy per rule.

use super::*;
use serde_json::json;

fn poly_json(terms: &[(u32, &str)]) -> Value {
    json!({ "nvars": 1, "terms": terms.iter().map(|(e, c)| json!([[e], c])).collect::<Vec<_>>() })
}

/// `4x^2 + 4x + 3 - s` is SOS with `s = 2` (an SOS variable of basis `[1]`),
/// as `[1, x] [[1, 2], [2, 4]] [1, x]^T`; also `x - c x == 0` with `c = 1`
/// and `s - 1 >= 0`.
fn valid() -> Value {
    json!({
        "format": FORMAT,
        "nvars": 1,
        "denominator": 1,
        "variables": [
            { "name": "s[0,0]", "value": { "gram": { "gram": 0, "i": 0, "j": 0 } } },
            { "name": "c", "value": { "free": "1" } }
        ],
        "sos_variables": [ { "name": "s", "basis": [[0]], "gram": [["2"]] } ],
        "sos_constraints": [ {
            "name": "sigma",
            "p": { "known": poly_json(&[(2, "4"), (1, "4"), (0, "3")]), "terms": [[0, poly_json(&[(0, "-1")])]] },
            "basis": [[0], [1]],
            "gram": [["1", "2"], ["2", "4"]]
        } ],
        "poly_equalities": [ {
            "name": "eq",
            "p": { "known": poly_json(&[(1, "1")]), "terms": [[1, poly_json(&[(1, "-1")])]] }
        } ],
        "scalar_constraints": [ {
            "expr": { "constant": "-1", "terms": [ { "var": 0, "coeff": "1" } ] },
            "kind": ">=0"
        } ]
    })
}

fn with(edit: impl FnOnce(&mut Value)) -> Result<Summary, CheckError> {
    let mut v = valid();
    edit(&mut v);
    check_value(&v)
}

fn message(r: Result<Summary, CheckError>) -> String {
    r.expect_err("the edit must be rejected").to_string()
}

fn q(s: &str) -> Q {
    rational(&json!(s), "").unwrap()
}

#[test]
fn the_valid_certificate_checks() {
    let s = check_value(&valid()).unwrap();
    assert_eq!(
        (
            s.sos_variables,
            s.sos_constraints,
            s.poly_equalities,
            s.scalar_constraints
        ),
        (1, 1, 1, 1)
    );
}

#[test]
fn a_changed_known_constant_breaks_the_identity() {
    let m = message(with(|v| {
        v["sos_constraints"][0]["p"]["known"] = poly_json(&[(2, "4"), (1, "4"), (0, "4")])
    }));
    assert!(
        m.contains("sigma is not m^T Q m") && m.contains("[0]"),
        "{m}"
    );
}

#[test]
fn a_symmetric_indefinite_gram_matrix_is_rejected() {
    // x^2 + 4x + 1 = [1, x] [[1, 2], [2, 1]] [1, x]^T, but the matrix is indefinite.
    let m = message(with(|v| {
        v["sos_constraints"][0]["p"]["known"] = poly_json(&[(2, "1"), (1, "4"), (0, "3")]);
        v["sos_constraints"][0]["gram"] = json!([["1", "2"], ["2", "1"]]);
    }));
    assert!(
        m.contains("not positive semidefinite") && m.contains("negative pivot -3"),
        "{m}"
    );
}

#[test]
fn a_zero_pivot_needs_a_zero_row() {
    assert!(check_psd(&[vec![q("0"), q("1")], vec![q("1"), q("0")]]).is_err());
    let ok = [
        vec![q("1"), q("1"), q("0")],
        vec![q("1"), q("1"), q("0")],
        vec![q("0"), q("0"), q("2/3")],
    ];
    assert_eq!(check_psd(&ok), Ok(()));
    let zero_then_bad = [
        vec![q("1"), q("1"), q("1")],
        vec![q("1"), q("1"), q("2")],
        vec![q("1"), q("2"), q("5")],
    ];
    let (row, why) = check_psd(&zero_then_bad).unwrap_err();
    assert_eq!(row, 1, "{why}");
}

#[test]
fn an_asymmetric_or_ragged_matrix_is_rejected() {
    assert!(check_psd(&[vec![q("1"), q("1")], vec![q("0"), q("1")]]).is_err());
    assert!(check_psd(&[vec![q("1")], vec![q("0"), q("1")]]).is_err());
    let m = message(with(|v| {
        v["sos_variables"][0]["gram"] = json!([["2", "0"]]);
    }));
    assert!(m.contains("sos_variables[0].gram"), "{m}");
}

#[test]
fn a_negative_multiplier_is_rejected() {
    let m = message(with(|v| v["sos_variables"][0]["gram"] = json!([["-1"]])));
    assert!(
        m.contains("SOS variable s is not positive semidefinite"),
        "{m}"
    );
}

#[test]
fn a_zero_denominator_or_non_number_is_an_error() {
    let m = message(with(|v| {
        v["sos_constraints"][0]["gram"][0][0] = json!("1/0")
    }));
    assert!(m.contains("zero denominator"), "{m}");
    let m = message(with(|v| v["variables"][1]["value"]["free"] = json!("one")));
    assert!(m.contains("not a rational number"), "{m}");
    let m = message(with(|v| v["variables"][1]["value"]["free"] = json!(1.5)));
    assert!(m.contains("expected a string"), "{m}");
}

#[test]
fn every_truncation_is_an_error_not_a_panic() {
    let text = serde_json::to_string_pretty(&valid()).unwrap();
    for cut in (0..text.len()).step_by(7) {
        assert!(check_str(&text[..cut]).is_err(), "prefix of {cut} bytes");
    }
    assert!(check_str(&text).is_ok());
}

#[test]
fn indices_out_of_range_are_rejected() {
    let m = message(with(|v| {
        v["sos_constraints"][0]["p"]["terms"][0][0] = json!(7);
    }));
    assert!(m.contains("variable index out of range"), "{m}");
    let m = message(with(|v| v["variables"][0]["value"]["gram"]["j"] = json!(1)));
    assert!(m.contains("no Gram entry (0, 0, 1)"), "{m}");
    let m = message(with(|v| {
        v["scalar_constraints"][0]["expr"]["terms"][0]["var"] = json!(2)
    }));
    assert!(m.contains("out of range"), "{m}");
}

#[test]
fn monomials_must_have_the_right_length_and_be_distinct() {
    let m = message(with(|v| {
        v["sos_constraints"][0]["basis"] = json!([[0], [1, 0]])
    }));
    assert!(m.contains("monomial of length 2, expected 1"), "{m}");
    let m = message(with(|v| {
        v["sos_constraints"][0]["basis"] = json!([[1], [1]])
    }));
    assert!(m.contains("duplicate basis monomial [1]"), "{m}");
    let m = message(with(|v| {
        v["sos_constraints"][0]["p"]["known"]["terms"] = json!([[[2], "1"], [[2], "0"]])
    }));
    assert!(m.contains("appears twice"), "{m}");
}

#[test]
fn a_reordered_basis_breaks_the_identity() {
    let m = message(with(|v| {
        v["sos_constraints"][0]["basis"] = json!([[1], [0]])
    }));
    assert!(m.contains("sigma is not m^T Q m"), "{m}");
    // The same polynomial with basis [x, 1] and the Gram matrix permuted to
    // match: a consistent reordering is accepted, as it should be.
    assert!(
        with(|v| {
            v["sos_constraints"][0]["basis"] = json!([[1], [0]]);
            v["sos_constraints"][0]["gram"] = json!([["4", "2"], ["2", "1"]]);
        })
        .is_ok()
    );
}

#[test]
fn equalities_and_scalar_constraints_are_evaluated() {
    let m = message(with(|v| v["variables"][1]["value"]["free"] = json!("2")));
    assert!(m.contains("polynomial equality eq fails"), "{m}");
    let m = message(with(|v| {
        v["scalar_constraints"][0]["expr"]["constant"] = json!("-3")
    }));
    assert!(
        m.contains("scalar constraint #0 (>=0) evaluates to -1"),
        "{m}"
    );
    let m = message(with(|v| v["scalar_constraints"][0]["kind"] = json!("==0")));
    assert!(m.contains("evaluates to 1"), "{m}");
}

#[test]
fn format_and_missing_fields_are_checked() {
    let m = message(with(|v| v["format"] = json!("something else")));
    assert!(m.contains("format"), "{m}");
    let m = message(with(|v| {
        v.as_object_mut().unwrap().remove("sos_constraints");
    }));
    assert!(m.contains("missing field \"sos_constraints\""), "{m}");
}

#[test]
fn huge_exponents_are_rejected_before_they_can_wrap() {
    // x^(2^31) squared would wrap to x^0 in u32 arithmetic.
    let m = message(with(|v| {
        v["sos_constraints"][0]["basis"] = json!([[0], [2147483648u64]])
    }));
    assert!(m.contains("exponent is not an integer from 0 to"), "{m}");
}
