//! `quatflux convert` on CSV: Euler angles, scalar-first quaternions, matrices.

use crate::{close, dir, p, run, table, write};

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
