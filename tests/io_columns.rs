//! CSV columns found by name in the library's reader: the expected order from any header order,
//! aliases, case, delimiters, and the options of `CsvOptions`.

use quatflux::io::{CsvOptions, Expect, Source};

/// Every row of a CSV `text` read as `expect` and `options` say, and whether by name.
fn read_csv(text: &str, expect: &Expect, options: &CsvOptions) -> Result<(Vec<f64>, bool), String> {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("t.csv");
    std::fs::write(&path, text).unwrap();
    let mut source = Source::open_with(&path, expect, None, options).map_err(|e| e.msg)?;
    let mut out = Vec::new();
    source
        .read(usize::MAX, &mut out)
        .map_err(|e| e.to_string())?;
    Ok((out, source.by_name()))
}

#[test]
fn csv_columns_are_found_by_name_in_the_expected_order() {
    let o = CsvOptions::default();
    let q = Expect::quaternions();
    // The header decides the order; the values come back x, y, z, w.
    assert_eq!(
        read_csv("w,x,y,z\n4,1,2,3\n", &q, &o),
        Ok((vec![1.0, 2.0, 3.0, 4.0], true))
    );
    assert_eq!(
        read_csv(",QW,text,qz,Qy,qX\n0,4,a b,3,2,1\n", &q, &o),
        Ok((vec![1.0, 2.0, 3.0, 4.0], true))
    );
    // The name the command writes wins over an alias.
    assert_eq!(
        read_csv("x,y,z,w,qx,qy,qz,qw\n9,9,9,9,1,2,3,4\n", &q, &o),
        Ok((vec![1.0, 2.0, 3.0, 4.0], true))
    );
    let e = read_csv("qx,qx,qy,qz,qw\n1,1,2,3,4\n", &q, &o).unwrap_err();
    assert!(
        e.starts_with("columns 1 and 2 are both named \"qx\""),
        "{e}"
    );
    // No known name and the count fits: vectors by position, as before; quaternions never.
    let v = Expect::vectors("vectors", "");
    assert_eq!(
        read_csv("a,b,c\n1,2,3\n", &v, &o),
        Ok((vec![1.0, 2.0, 3.0], false))
    );
    assert!(read_csv("a,b,c,d\n1,2,3,4\n", &q, &o).is_err());
    let g = Expect::vectors("angular rates", "g");
    assert_eq!(
        read_csv("GZ,gy,gx\n3,2,1\n", &g, &o),
        Ok((vec![1.0, 2.0, 3.0], true))
    );
    assert_eq!(
        read_csv("z,y,x\n3,2,1\n", &g, &o),
        Ok((vec![1.0, 2.0, 3.0], true))
    );
    let e = read_csv("gx,gy,t\n1,2,3\n", &g, &o).unwrap_err();
    assert_eq!(
        e,
        "no column gz: angular rates need the columns gx,gy,gz (or x,y,z), the header has \
         gx,gy,t; add or rename the columns, or map them with --columns NAME=HEADER"
    );
    let m = Expect::matrices();
    let text = "m22,m21,m20,m12,m11,m10,m02,m01,m00\n9,8,7,6,5,4,3,2,1\n";
    let want: Vec<f64> = (1..=9).map(f64::from).collect();
    assert_eq!(read_csv(text, &m, &o), Ok((want, true)));
}

#[test]
fn csv_options_set_the_header_the_delimiter_and_other_names() {
    let q = Expect::quaternions();
    let o = CsvOptions::default();
    let e = read_csv("0,0,0,1\n0,0,1,0\n", &q, &o).unwrap_err();
    assert!(e.starts_with("the first line (0,0,0,1) is numbers"), "{e}");
    let none = CsvOptions {
        header: false,
        ..CsvOptions::default()
    };
    assert_eq!(
        read_csv("0,0,0,1\n0,0,1,0\n", &q, &none),
        Ok((vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0], false))
    );
    assert_eq!(
        read_csv("x\ty\tz\tw\n1\t2\t3\t4\n", &q, &o).unwrap().0,
        [1.0, 2.0, 3.0, 4.0]
    );
    assert_eq!(
        read_csv("w;x;y;z\n4;1;2;3\n", &q, &o).unwrap().0,
        [1.0, 2.0, 3.0, 4.0]
    );
    let comma = CsvOptions {
        delimiter: Some(b','),
        ..CsvOptions::default()
    };
    assert!(read_csv("w;x;y;z\n4;1;2;3\n", &q, &comma).is_err());
    let renamed = CsvOptions {
        rename: vec![("QW".into(), "scalar".into())],
        ..CsvOptions::default()
    };
    assert_eq!(
        read_csv("scalar,x,y,z\n4,1,2,3\n", &q, &renamed).unwrap().0,
        [1.0, 2.0, 3.0, 4.0]
    );
    let e = read_csv(
        "x,y,z\n1,2,3\n\n4,5,6\n",
        &Expect::vectors("vectors", ""),
        &o,
    )
    .unwrap_err();
    assert!(e.contains("line 3: a blank line between rows"), "{e}");
    // Euler names match in case: ZYX and zyx are different sequences.
    let zyx = Expect::euler("ZYX");
    assert_eq!(
        read_csv("angle2_Y,angle1_Z,angle3_X\n2,1,3\n", &zyx, &o)
            .unwrap()
            .0,
        [1.0, 2.0, 3.0]
    );
    assert!(read_csv("angle1_z,angle2_y,angle3_x\n1,2,3\n", &zyx, &o).is_err());
}
