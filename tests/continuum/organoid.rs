//! The paper's organoid numbers (`sec:bvm`, `app:lumen_pressure`; docs/validation.md rows 8 and
//! 9): closed forms of a few lines that no code of the library needs, so they live here, with
//! the numbers they reproduce.

/// ψ_theo = h/A^{1/2} = 2^{1/2} 3^{-1/4} (Γ_a + Γ_b)/Γ_l of the flat hexagonal VM cell
/// (`eq:equilibrium_cell_height_hex`, tensions in units of Γ_l).
fn psi_theo(gamma_a: f64, gamma_b: f64, gamma_l: f64) -> f64 {
    2f64.sqrt() * 3f64.powf(-0.25) * (gamma_a + gamma_b) / gamma_l
}

/// Undeformed shell radius R0 = (ψ_exp/ψ_theo)^{1/3} R.
fn undeformed_radius(psi_exp: f64, psi_theo: f64, r: f64) -> f64 {
    (psi_exp / psi_theo).cbrt() * r
}

/// Lumen pressure P = (Γ_a+Γ_b)/Γ_l Γ0 (2/R − 2 R0³/R⁴) of a shell stretched from R0 to R (the
/// VM's nonlinear stretching energy density); pascal for Γ0 in N/m and radii in m.
fn lumen_pressure(gamma_a: f64, gamma_b: f64, gamma_l: f64, gamma0: f64, r: f64, r0: f64) -> f64 {
    (gamma_a + gamma_b) / gamma_l * gamma0 * (2.0 / r - 2.0 * r0.powi(3) / r.powi(4))
}

/// P dV = d(e A0) checked by finite differences of the energy e(λ) A0 with λ = R/R0.
#[test]
fn pressure_is_the_derivative_of_the_stretching_energy() {
    let (ga, gb, gl, g0, r0) = (1.02, 1.06, 0.97, 5e-3, 18e-6);
    let energy = |r: f64| {
        let l = r / r0;
        (ga + gb) / gl * g0 * (l * l + 2.0 / l - 3.0) * 4.0 * std::f64::consts::PI * r0 * r0
    };
    let r = 22e-6;
    let dr = 1e-12;
    let p_fd =
        (energy(r + dr) - energy(r - dr)) / (2.0 * dr) / (4.0 * std::f64::consts::PI * r * r);
    let p = lumen_pressure(ga, gb, gl, g0, r, r0);
    assert!(((p - p_fd) / p).abs() < 1e-6, "{p} vs {p_fd}");
}

#[test]
fn papers_organoid_numbers() {
    let psi = psi_theo(1.02, 1.06, 0.97);
    assert!((psi - 2.3).abs() < 0.01, "ψ_theo = {psi}");
    let r0 = undeformed_radius(1.3, psi, 22e-6);
    assert!((r0 * 1e6 - 18.2).abs() < 0.1, "R0 = {} µm", r0 * 1e6);
    // The paper rounds R0 to 18 µm before computing P ≈ 440 Pa.
    let p = lumen_pressure(1.02, 1.06, 0.97, 5e-3, 22e-6, 18e-6);
    assert!((p - 440.0).abs() < 5.0, "P = {p} Pa");
}
