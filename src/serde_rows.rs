//! Serde adapters that write nalgebra matrices as JSON arrays of rows and
//! vectors as plain arrays, the layout of every empc file format.
//! Use as `#[serde(with = "empc::serde_rows::matrix")]` or `... ::vector`.

/// `DMatrix<f64>` as an array of rows.
pub mod matrix {
    use nalgebra::DMatrix;
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
        let rows: Vec<Vec<f64>> = (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect();
        rows.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DMatrix<f64>, D::Error> {
        let rows: Vec<Vec<f64>> = Vec::deserialize(d)?;
        let ncols = rows.first().map_or(0, |r| r.len());
        if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != ncols) {
            return Err(D::Error::custom(format!(
                "row {i} has {} entries, expected {ncols}",
                r.len()
            )));
        }
        Ok(DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
    }
}

/// `DVector<f64>` as an array.
pub mod vector {
    use nalgebra::DVector;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &DVector<f64>, s: S) -> Result<S::Ok, S::Error> {
        v.as_slice().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DVector<f64>, D::Error> {
        Ok(DVector::from_vec(Vec::deserialize(d)?))
    }
}

/// `Vec<DVector<f64>>` as an array of arrays.
pub mod vectors {
    use nalgebra::DVector;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[DVector<f64>], s: S) -> Result<S::Ok, S::Error> {
        let rows: Vec<&[f64]> = v.iter().map(|x| x.as_slice()).collect();
        rows.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<DVector<f64>>, D::Error> {
        let rows: Vec<Vec<f64>> = Vec::deserialize(d)?;
        Ok(rows.into_iter().map(DVector::from_vec).collect())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize, PartialEq, Debug)]
    struct Both {
        #[serde(with = "super::matrix")]
        m: DMatrix<f64>,
        #[serde(with = "super::vector")]
        v: DVector<f64>,
    }

    #[test]
    fn rows_round_trip() {
        let b = Both {
            m: DMatrix::from_row_slice(2, 3, &[1., 2., 3., 4., 5., 6.]),
            v: DVector::from_vec(vec![7., 8.]),
        };
        let text = serde_json::to_string(&b).unwrap();
        assert_eq!(text, r#"{"m":[[1.0,2.0,3.0],[4.0,5.0,6.0]],"v":[7.0,8.0]}"#);
        assert_eq!(serde_json::from_str::<Both>(&text).unwrap(), b);
        assert!(serde_json::from_str::<Both>(r#"{"m":[[1.0],[1.0,2.0]],"v":[]}"#).is_err());
    }
}
