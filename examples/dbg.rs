use bauv::analysis::DesignSpec;
fn main() {
    for (f, d) in [(6.0, 0.0), (6.0, 0.15), (8.0, 0.0), (8.0, 0.15)] {
        let spec = DesignSpec { freq: f, d_cg: d, ..DesignSpec::default() };
        let p = spec.analyze().unwrap();
        let l = p.lqr.as_ref().unwrap();
        println!("{f} {d} zeros {:?} it {} res {:.2e} K {:.6} Pnorm {:.3e} rho {:.6}", p.transfer.zeros.iter().map(|z| (z.re*1e4).round()/1e4).collect::<Vec<_>>(), l.iterations, l.riccati_residual, l.gain, l.P.norm(), l.spectral_radius());
        println!("   d {:.6}  C d deg {:.4}", p.model.d.transpose(), p.model.d[2].to_degrees());
    }
}
