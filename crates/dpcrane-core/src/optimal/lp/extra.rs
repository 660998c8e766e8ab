//! Rows a caller adds to every subset program of the row generation
//! ([`LpSetup::solve_extended`]): linear rows in the normalized coefficients ξ of every
//! basis function (fixed ones included: their part moves to the right-hand side), the
//! peak usage u and auxiliary columns after u. The robust planner (`optimal::robust`)
//! writes the residual swing of each design model (second-order cones, [`ExtraCone`])
//! and the swing limits of the models here; the rows do not take part in the exchange
//! (they are in every subset).

/// One row Σ_j `basis[j]` ξ_j + `usage` u + Σ `aux` ≤ `rhs`.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraRow {
    /// Coefficient of the normalized coefficient ξ_j of every basis function j (length
    /// [`super::LpSetup::basis`]'s `len()`).
    pub basis: Vec<f64>,
    /// Coefficient of the peak usage u.
    pub usage: f64,
    /// (auxiliary column k, coefficient): column k is the program's column
    /// free-count + 1 + k.
    pub aux: Vec<(usize, f64)>,
    /// Right-hand side.
    pub rhs: f64,
}

/// A second-order cone of rows: with s_k = `rhs` − (the row's left side) for each row k
/// ([`ExtraRow`] read as s_k ≥ 0 for an inequality), s_0 ≥ ‖(s_1, …)‖.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraCone {
    /// The rows, the bound s_0 first (at least two).
    pub rows: Vec<ExtraRow>,
}

/// The extra rows of one program and its auxiliary columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExtraRows {
    /// Auxiliary columns after u (free variables; the rows must bound them).
    pub columns: usize,
    /// The rows.
    pub rows: Vec<ExtraRow>,
    /// The cones, after the rows.
    pub cones: Vec<ExtraCone>,
}
