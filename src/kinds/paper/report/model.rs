//! The model section: the parameters, the CFD fin data and the zeros of the design points.

use super::*;

/// A parameter of the model section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamRow {
    /// Symbol.
    pub symbol: String,
    /// Value.
    pub value: String,
    /// Unit.
    pub unit: String,
}

/// The model section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelContext {
    /// Parameters.
    pub params: Vec<ParamRow>,
    /// A, formatted.
    pub a: Vec<Row>,
    /// B0, formatted.
    pub b0: Vec<Row>,
    /// Open-loop poles, formatted.
    pub poles: Vec<String>,
    /// Stability statement.
    pub stability: String,
}

/// The fin-forcing section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FinContext {
    /// The figure.
    pub figure: FigureFile,
    /// (bias, mean f_y, mean m_y) rows.
    pub means: Vec<Row>,
}

/// The zeros table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroRow {
    /// Design point.
    pub design: String,
    /// Cases at this design point.
    pub cases: String,
    /// Zeros printed in the paper.
    pub paper: String,
    /// Zeros computed here.
    pub toolbox: String,
    /// Largest |z|.
    pub max_modulus: String,
    /// Verdict.
    pub verdict: String,
    /// Agreement with the paper.
    pub agreement: String,
}

pub(super) fn model_context(r: &PaperResults) -> ModelContext {
    let v = &r.model.vehicle;
    let p = |symbol: &str, value: f64, unit: &str| ParamRow {
        symbol: symbol.into(),
        value: num(value, 4),
        unit: unit.into(),
    };
    let matrix = |rows: &[Vec<f64>]| -> Vec<Row> {
        rows.iter()
            .map(|row| row.iter().map(|x| num(*x, 6)).collect())
            .collect()
    };
    ModelContext {
        params: vec![
            p("U", v.u, "m/s"),
            p("l", v.length, "m"),
            p("m", v.mass, "kg"),
            p("I_z", v.iz, "kg·m²"),
            p("x_G", v.xg, "m"),
            p("y_G", v.yg, "m"),
            p("Y_v̇", v.y_vdot, "kg"),
            p("Y_ṙ", v.y_rdot, "kg·m"),
            p("Y_v", v.y_v, "kg/m"),
            p("Y_r", v.y_r, "kg"),
            p("N_v̇", v.n_vdot, "kg·m"),
            p("N_ṙ", v.n_rdot, "kg·m²"),
            p("N_v", v.n_v, "kg"),
            p("N_r", v.n_r, "kg·m"),
        ],
        a: matrix(&r.model.a.iter().map(|x| x.to_vec()).collect::<Vec<_>>()),
        b0: matrix(&r.model.b0.iter().map(|x| x.to_vec()).collect::<Vec<_>>()),
        poles: root_list(&r.model.open_loop_poles, 4),
        stability: if r.model.directionally_unstable {
            format!(
                "The vehicle is directionally unstable: the open-loop pole at {} lies in the right half-plane, so without control a small yaw disturbance grows.",
                roots(&r.model.unstable_poles, 4)
            )
        } else {
            "The vehicle is directionally stable (no open-loop pole in the right half-plane)."
                .into()
        },
    }
}

pub(super) fn cfd_tables(r: &PaperResults) -> [Vec<Row>; 3] {
    let fmt_rows = |rows: &[[f64; 5]]| -> Vec<Row> {
        rows.iter()
            .map(|row| {
                let mut out = vec![format!("{}", row[0] as i64)];
                out.extend(row[1..].iter().map(|x| num(*x, 2)));
                out
            })
            .collect()
    };
    [
        r.cfd_tables
            .mean_coefficients
            .iter()
            .map(|row| vec![format!("{}", row[0] as i64), num(row[1], 2), num(row[2], 2)])
            .collect(),
        fmt_rows(&r.cfd_tables.harmonics_bias_0),
        fmt_rows(&r.cfd_tables.harmonics_bias_20),
    ]
}

/// One row per design point, in case order.
pub(super) fn zero_rows(r: &PaperResults) -> Vec<ZeroRow> {
    let mut rows: Vec<ZeroRow> = Vec::new();
    let mut seen: Vec<(f64, f64, u32)> = Vec::new();
    for c in &r.cases {
        let key = (c.spec.freq, c.spec.d_cg, c.spec.n_s);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let names: Vec<&str> = r
            .cases
            .iter()
            .filter(|o| (o.spec.freq, o.spec.d_cg, o.spec.n_s) == key)
            .map(|o| {
                if o.spec.figure.is_empty() {
                    o.spec.name.as_str()
                } else {
                    o.spec.figure.as_str()
                }
            })
            .collect();
        let z: Vec<Cx> = c
            .design
            .zeros
            .iter()
            .map(|z| Cx { re: z.re, im: z.im })
            .collect();
        let paper = &c.spec.paper_zeros;
        rows.push(ZeroRow {
            design: format!(
                "{} Hz, d_cg = {} m, n_s = {}",
                c.spec.freq, c.spec.d_cg, c.spec.n_s
            ),
            cases: names.join(", "),
            paper: if paper.is_empty() {
                "—".into()
            } else {
                reals(paper, 4)
            },
            toolbox: roots(&z, 4),
            max_modulus: num(c.max_zero_modulus, 4),
            verdict: if c.design.nonminimum_phase {
                "nonminimum phase".into()
            } else {
                "minimum phase".into()
            },
            agreement: match c.paper_zero_error {
                None => "—".to_string(),
                Some(e) if e < 5e-4 => "agrees to four decimals".to_string(),
                Some(e) => format!("differs by up to {}", num(e, 4)),
            },
        });
    }
    rows
}
