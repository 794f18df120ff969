//! `quatflux integrate` and `quatflux chain` on CSV.

use crate::{close, dir, p, run, table, write};

#[test]
fn integrate_and_chain() {
    let d = dir("integrate");
    let g = write(&d.join("g.csv"), "gx,gy,gz\n0,0,1\n0,0,1\n0,0,1\n");
    let out = d.join("o.csv");
    // Start at −90° about z (a value that begins with a minus sign, in the --opt=value form).
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let initial = format!("--initial=0,0,{},{h}", -h);
    let o = run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.5",
        "--out",
        p(&out),
        &initial,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, rows) = table(&out);
    for (k, row) in rows.iter().enumerate() {
        let angle = -std::f64::consts::FRAC_PI_2 + 0.5 * (k + 1) as f64;
        close(
            row,
            &[0.0, 0.0, (angle / 2.0).sin(), (angle / 2.0).cos()],
            1e-15,
        );
    }
    // chain of two per row = compose.
    let c = write(
        &d.join("c.csv"),
        "ax,ay,az,aw,bx,by,bz,bw\n1,0,0,1,0,1,0,1\n",
    );
    let out = d.join("chain.csv");
    assert!(
        run(&["chain", "--quats", p(&c), "--out", p(&out)])
            .status
            .success()
    );
    // (0,1,0,1) ⊗ (1,0,0,1): the second applied after the first.
    close(&table(&out).1[0], &[1.0, 1.0, -1.0, 1.0], 1e-15);
}
