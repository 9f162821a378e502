//! Which continuum option set do the discrete VM shells support? Reads the shell validation table
//! (`data/vm_shells_tipvm.csv`, written by `cargo run --release --example vm_validation`) and prints,
//! for every option set, the RMS difference of the pentagon's δ/2 and apical/basal area ratio between
//! the tip-vm continuum minimum and the largest converged shell at each Γ, plus the continuum's
//! collapse Γ. Writes `data/arbiter.csv`.
use bubbly::continuum::{scene::*, solve};
use bubbly::params::*;
use std::collections::BTreeMap;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "data/vm_shells_tipvm.csv".into());
    let mut rdr = csv::Reader::from_path(&path)
        .map_err(|e| format!("{path}: {e} (run the vm_validation example first)"))?;
    // Largest converged T at each Γ (Γ in thousandths as the key).
    let mut best: BTreeMap<i64, (u32, f64, f64)> = BTreeMap::new();
    for rec in rdr.deserialize::<BTreeMap<String, String>>() {
        let r = rec?;
        if r["converged"] != "true" || r["t2"] != "0" {
            continue;
        }
        let t: u32 = r["t1"].parse()?;
        let g: f64 = r["gamma"].parse()?;
        let key = (g * 1000.0).round() as i64;
        let v = (
            t,
            r["pentagon_half_angle_deg"].parse()?,
            r["pentagon_area_ratio"].parse()?,
        );
        if best.get(&key).is_none_or(|b| b.0 < t) {
            best.insert(key, v);
        }
    }
    if best.is_empty() {
        return Err("no converged (T,0) shells in the table".into());
    }
    let mut out = csv::Writer::from_path("data/arbiter.csv")?;
    out.write_record([
        "r0",
        "k_ico",
        "formulas",
        "rms_half_angle_deg",
        "rms_area_ratio",
        "vm_collapse_gamma",
        "points",
    ])?;
    println!(
        "shells used (Γ: T): {:?}",
        best.iter()
            .map(|(k, v)| (*k as f64 / 1000.0, v.0))
            .collect::<Vec<_>>()
    );
    println!(
        "{:<8} {:<11} {:<10} {:>12} {:>12} {:>10}",
        "r0", "k_ico", "formulas", "rms δ/2 (°)", "rms ratio", "collapse Γ"
    );
    for r0 in [R0Choice::Mid, R0Choice::Apical, R0Choice::Basal] {
        for k_ico in [KIco::Off, KIco::InYoung, KIco::InKappa, KIco::InBending] {
            for formulas in [Formulas::Corrected, Formulas::Printed] {
                let options = Options {
                    r0,
                    free_cap: FreeCap::Basal,
                    k_ico,
                    formulas,
                    ..Options::default()
                };
                let (mut s_h, mut s_r, mut n) = (0.0, 0.0, 0usize);
                for (&key, &(_, h, ratio)) in &best {
                    let mut spec = SceneSpec::new(SceneKind::TipVm, 5, key as f64 / 1000.0)?;
                    spec.options = options;
                    let r = solve::vm_reference(&Scene::new(spec)?)?;
                    s_h += (r.half_angle.to_degrees() - h).powi(2);
                    s_r += (r.area_ratio - ratio).powi(2);
                    n += 1;
                }
                let mut spec = SceneSpec::new(SceneKind::TipVm, 5, 1.0)?;
                spec.options = options;
                let collapse = solve::vm_collapse_gamma(&spec, 0.2, 6.0, 1e-5)
                    .map(|g| format!("{g:.3}"))
                    .unwrap_or_else(|_| "none".into());
                let (rh, rr) = ((s_h / n as f64).sqrt(), (s_r / n as f64).sqrt());
                println!(
                    "{:<8} {:<11} {:<10} {:>12.2} {:>12.3} {:>10}",
                    format!("{r0:?}"),
                    format!("{k_ico:?}"),
                    format!("{formulas:?}"),
                    rh,
                    rr,
                    collapse
                );
                out.write_record([
                    format!("{r0:?}"),
                    format!("{k_ico:?}"),
                    format!("{formulas:?}"),
                    rh.to_string(),
                    rr.to_string(),
                    collapse,
                    n.to_string(),
                ])?;
            }
        }
    }
    out.flush()?;
    Ok(())
}
