use super::*;

#[test]
fn round_trip_is_bit_exact_in_all_encodings() {
    let cloud = awkward_cloud();
    for enc in ENCODINGS {
        let bytes = write_pcd(cloud.view(), enc).unwrap();
        let back = read_pcd(&bytes).unwrap();
        assert_eq!(back.encoding, enc);
        assert_eq!((back.cloud.width(), back.cloud.height()), (16, 12));
        assert_eq!(bits(&back.cloud), bits(&cloud), "{enc:?}");
        assert_eq!(back.viewpoint, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    }
}

#[test]
fn binary_encodings_keep_nan_payloads() {
    let odd_nans = [
        f32::from_bits(0xffc0_0001),
        f32::from_bits(0x7f80_0001),
        -f32::NAN,
    ];
    let cloud = OrganizedCloud::new(3, 1, vec![odd_nans, [1.0, 2.0, 3.0], odd_nans]).unwrap();
    for enc in [DataEncoding::Binary, DataEncoding::BinaryCompressed] {
        let back = read_pcd(&write_pcd(cloud.view(), enc).unwrap()).unwrap();
        assert_eq!(bits(&back.cloud), bits(&cloud), "{enc:?}");
    }
    // Text cannot carry a payload: ascii reads every NaN back as the canonical one.
    let back = read_pcd(&write_pcd(cloud.view(), DataEncoding::Ascii).unwrap()).unwrap();
    assert!(
        back.cloud.points()[0]
            .iter()
            .all(|v| v.to_bits() == f32::NAN.to_bits())
    );
}

#[test]
fn writes_pcl_header_and_ascii_style() {
    let cloud = OrganizedCloud::new(2, 1, vec![[0.5, -1.25, 1.0], [f32::NAN; 3]]).unwrap();
    let text = String::from_utf8(write_pcd(cloud.view(), DataEncoding::Ascii).unwrap()).unwrap();
    assert_eq!(
        text,
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n\
         COUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0.5 -1.25 1\nnan nan nan\n"
    );
}

/// Written by C++ `std::ostream` with precision 8 and the classic locale, exactly as PCL's
/// `PCDWriter::writeASCII` formats floats (g++ 13); the hex is each value's f32 bits.
const PCL_ASCII: &str = "# .PCD v0.7 - Point Cloud Data file format
VERSION 0.7
FIELDS x y z
SIZE 4 4 4
TYPE F F F
COUNT 1 1 1
WIDTH 3
HEIGHT 2
VIEWPOINT 0 0 0 1 0 0 0
POINTS 6
DATA ascii
0.1 -0.2 1.0034567
nan nan nan
9.9999997e-06 -3.4028235e+38 0.80000001
-0.31415927 0 2.5
123456.79 1.1754944e-38 -0
0.30000001 0.69999999 0.99999988
";

const PCL_ASCII_BITS: [[u32; 3]; 6] = [
    [0x3dcccccd, 0xbe4ccccd, 0x3f807145],
    [0x7fc00000, 0x7fc00000, 0x7fc00000],
    [0x3727c5ac, 0xff7fffff, 0x3f4ccccd],
    [0xbea0d97c, 0x0, 0x40200000],
    [0x47f12065, 0x800000, 0x80000000],
    [0x3e99999a, 0x3f333333, 0x3f7ffffe],
];

#[test]
fn pcl_written_ascii_parses() {
    let pcd = read_pcd(PCL_ASCII.as_bytes()).unwrap();
    assert_eq!(
        (pcd.cloud.width(), pcd.cloud.height(), pcd.encoding),
        (3, 2, DataEncoding::Ascii)
    );
    assert_eq!(bits(&pcd.cloud), PCL_ASCII_BITS);
    // Windows line ends and a final line without newline are fine too.
    let crlf = PCL_ASCII.replace('\n', "\r\n");
    assert_eq!(
        bits(&read_pcd(crlf.trim_end().as_bytes()).unwrap().cloud),
        PCL_ASCII_BITS
    );
}

#[test]
fn extra_fields_are_skipped_in_every_encoding() {
    // PCL's PointXYZRGB in ascii: rgb printed as an integer; normals and padding around.
    let ascii = "# .PCD v0.7 - Point Cloud Data file format\nVERSION .7\nFIELDS rgb x _ y z normal\n\
                 SIZE 4 4 1 4 4 4\nTYPE F F U F F F\nCOUNT 1 1 3 1 1 3\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n\
                 DATA ascii\n4278190335 0.5 0 0 0 -0.5 2 0 0 1\n\n16711680 nan 1 2 3 nan nan 0 1 0\n";
    let pcd = read_pcd(ascii.as_bytes()).unwrap();
    assert_eq!(pcd.cloud.points()[0], [0.5, -0.5, 2.0]);
    assert!(pcd.cloud.points()[1].iter().all(|v| v.is_nan()));

    // Binary and binary_compressed with an rgba field before x and a double after z.
    let pts = [[0.25f32, -1.0, 1.5], [f32::NAN, 7.0, 0.8]];
    let head = |data: &str| {
        format!(
            "VERSION 0.7\nFIELDS rgba x y z t\nSIZE 4 4 4 4 8\nTYPE U F F F F\nCOUNT 1 1 1 1 1\n\
             WIDTH 1\nHEIGHT 2\nVIEWPOINT 1 2 3 0 1 0 0\nPOINTS 2\nDATA {data}\n"
        )
    };
    let mut binary = head("binary").into_bytes();
    for (i, p) in pts.iter().enumerate() {
        binary.extend_from_slice(&(0xdead_beef_u32 + i as u32).to_le_bytes());
        p.iter()
            .for_each(|v| binary.extend_from_slice(&v.to_le_bytes()));
        binary.extend_from_slice(&(i as f64 + 0.5).to_le_bytes());
    }
    let mut planes = Vec::new();
    planes.extend_from_slice(&[0xaa; 8]);
    for axis in 0..3 {
        pts.iter()
            .for_each(|p| planes.extend_from_slice(&p[axis].to_le_bytes()));
    }
    planes.extend_from_slice(&[0x55; 16]);
    let packed = crate::lzf::compress(&planes);
    let mut compressed = head("binary_compressed").into_bytes();
    compressed.extend_from_slice(&(packed.len() as u32).to_le_bytes());
    compressed.extend_from_slice(&(planes.len() as u32).to_le_bytes());
    compressed.extend_from_slice(&packed);
    for file in [binary, compressed] {
        let pcd = read_pcd(&file).unwrap();
        assert_eq!((pcd.cloud.width(), pcd.cloud.height()), (1, 2));
        assert_eq!(pcd.viewpoint, [1.0, 2.0, 3.0, 0.0, 1.0, 0.0, 0.0]);
        let got: Vec<[u32; 3]> = pcd
            .cloud
            .points()
            .iter()
            .map(|p| p.map(f32::to_bits))
            .collect();
        let want: Vec<[u32; 3]> = pts.iter().map(|p| p.map(f32::to_bits)).collect();
        assert_eq!(got, want);
    }
}

#[test]
fn files_round_trip_on_disk() {
    let dir = std::env::temp_dir().join(format!("temper-pcd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cloud = awkward_cloud();
    for enc in ENCODINGS {
        let path = dir.join(format!("{}.pcd", enc.keyword()));
        write_pcd_file(&path, cloud.view(), enc).unwrap();
        assert_eq!(bits(&read_pcd_file(&path).unwrap().cloud), bits(&cloud));
    }
    let missing = read_pcd_file(&dir.join("none.pcd"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("none.pcd"), "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Reads the organized PCD files of PCL's test suite when `TEMPER_PCL_TEST_DIR` points at a
/// PCL checkout's `test/` folder (they are not vendored: 2 MB each).
#[test]
#[ignore = "needs TEMPER_PCL_TEST_DIR"]
fn reads_pcl_test_files() {
    let dir = std::path::PathBuf::from(
        std::env::var("TEMPER_PCL_TEST_DIR").expect("TEMPER_PCL_TEST_DIR"),
    );
    for name in [
        "table_scene_mug_stereo_textured.pcd",
        "five_people.pcd",
        "office1.pcd",
    ] {
        let pcd = read_pcd_file(&dir.join(name)).unwrap();
        assert_eq!(
            (pcd.cloud.width(), pcd.cloud.height()),
            (640, 480),
            "{name}"
        );
        assert_eq!(pcd.encoding, DataEncoding::BinaryCompressed);
        let valid = pcd
            .cloud
            .points()
            .iter()
            .filter(|p| crate::cloud::is_valid(p))
            .count();
        assert!(valid > 100_000, "{name}: {valid}");
    }
    for name in ["sac_plane_test.pcd", "bun0.pcd", "milk.pcd"] {
        let pcd = read_pcd_file(&dir.join(name)).unwrap();
        assert!(
            pcd.cloud.points().iter().all(crate::cloud::is_valid),
            "{name}"
        );
    }
}
