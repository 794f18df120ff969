//! `quatflux convert`: Euler angles, scalar-first quaternions, matrices (and their NPY shapes).

use crate::{close, dir, err, max_diff, npy, ok, p, run, run_cpu, table, write};

#[test]
fn convert_euler_to_scalar_first_quaternions_and_back() {
    let d = dir("convert");
    // Names the command cannot place are refused (for ZYX, is `roll,pitch,yaw` Z first?); mapped
    // with --columns, or named as the command writes them, they are read.
    let e = write(&d.join("e.csv"), "yaw,pitch,roll\n-60,90,30\n10,20,30\n");
    let q = d.join("q.csv");
    let refused = run(&[
        "convert",
        "--from",
        "euler:ZYX",
        "--to",
        "quat",
        "--degrees",
        "--input",
        p(&e),
        "--out",
        p(&q),
    ]);
    assert!(!refused.status.success(), "unknown Euler names are refused");
    let msg = String::from_utf8_lossy(&refused.stderr);
    assert!(
        msg.contains("angle1_Z"),
        "the expected names are given: {msg}"
    );
    let o = run(&[
        "convert",
        "--columns",
        "angle1_Z=yaw,angle2_Y=pitch,angle3_X=roll",
        "--from",
        "euler:ZYX",
        "--to",
        "quat",
        "--degrees",
        "--input",
        p(&e),
        "--out",
        p(&q),
        "--scalar-first",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = table(&q);
    assert_eq!(header, "qw,qx,qy,qz");
    // Seed example 4: 1/2 + i/2 + j/2 − k/2.
    close(&rows[0], &[0.5, 0.5, 0.5, -0.5], 1e-15);
    let back = d.join("back.csv");
    let o = run(&[
        "convert",
        "--from",
        "quat",
        "--to",
        "euler:ZYX",
        "--degrees",
        "--input",
        p(&q),
        "--out",
        p(&back),
        "--scalar-first",
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 2 rows are at gimbal lock"));
    let (header, rows) = table(&back);
    assert_eq!(header, "angle1_Z,angle2_Y,angle3_X");
    close(&rows[0], &[-90.0, 90.0, 0.0], 1e-6);
    close(&rows[1], &[10.0, 20.0, 30.0], 1e-12);
    // A matrix that is not quite orthogonal is projected, and the user is told.
    let m = write(
        &d.join("m.csv"),
        "m00,m01,m02,m10,m11,m12,m20,m21,m22\n1.01,0,0,0,1,0,0,0,1\n",
    );
    let mq = d.join("mq.csv");
    let o = run(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "quat",
        "--input",
        p(&m),
        "--out",
        p(&mq),
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 1 matrices were not orthogonal"));
    close(&table(&mq).1[0], &[0.0, 0.0, 0.0, 1.0], 1e-12);
}

#[test]
fn matrices_are_written_n_3_3_or_n_9_on_request_and_both_read_back() {
    let d = dir("matrix-shape");
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // 90° about z, then 180° about x: their matrices, row-major.
    let q = write(
        &d.join("q.csv"),
        &format!("qx,qy,qz,qw\n0,0,{h},{h}\n1,0,0,0\n"),
    );
    let want = [
        0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, //
        1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0,
    ];
    let to_matrix = |out: &str, extra: &[&str]| {
        let out = d.join(out);
        let mut args = vec!["convert", "--from", "quat", "--to", "matrix"];
        args.extend(["--input", p(&q), "--out", p(&out)]);
        args.extend(extra);
        ok(&run_cpu(&args));
        out
    };
    let square = to_matrix("square.npy", &[]);
    let (_, shape, got) = npy(&square);
    assert_eq!(shape, vec![2, 3, 3], "numpy's (N, 3, 3) by default");
    assert!(max_diff(&got, &want) < 1e-15, "{got:?}");
    let explicit = to_matrix("explicit.npy", &["--matrix-shape", "3x3"]);
    assert_eq!(npy(&explicit).1, vec![2, 3, 3]);
    let flat = to_matrix("flat.npy", &["--matrix-shape", "9"]);
    let (_, shape, got) = npy(&flat);
    assert_eq!(shape, vec![2, 9], "(N, 9) on request");
    assert!(max_diff(&got, &want) < 1e-15, "{got:?}");
    // A CSV row is m00 … m22 whatever the shape.
    let csv = to_matrix("m.csv", &[]);
    let (header, rows) = table(&csv);
    assert_eq!(header, "m00,m01,m02,m10,m11,m12,m20,m21,m22");
    close(&rows.concat(), &want, 1e-15);
    // (N, 3, 3), (N, 9) and the CSV all read back to the same quaternions.
    for input in [&square, &flat, &csv] {
        let back = d.join("back.csv");
        ok(&run_cpu(&[
            "convert",
            "--from",
            "matrix",
            "--to",
            "quat",
            "--input",
            p(input),
            "--out",
            p(&back),
        ]));
        let rows = table(&back).1;
        close(&rows[0], &[0.0, 0.0, h, h], 1e-15);
        // 180°: q and -q are one rotation.
        let x = if rows[1][0] < 0.0 { -1.0 } else { 1.0 };
        close(&rows[1], &[x, 0.0, 0.0, 0.0], 1e-15);
    }
    // The option shapes matrices only.
    let e = err(&run_cpu(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "quat",
        "--matrix-shape",
        "9",
        "--input",
        p(&csv),
        "--out",
        p(&d.join("x.csv")),
    ]));
    assert!(
        e.contains("--matrix-shape shapes a matrix output: it needs --to matrix"),
        "{e}"
    );
}
