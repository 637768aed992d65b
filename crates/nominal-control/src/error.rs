//! The crate's one error type.

/// Why a controller could not be constructed or a response not measured.
///
/// Every parameter variant names the offending field and its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A parameter that must be strictly positive and finite was not.
    #[error("{field}: must be positive and finite, got {value}")]
    NotPositiveFinite {
        /// Name of the field, as spelled in the configuration.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A parameter that must be non-negative and finite was not.
    #[error("{field}: must be non-negative and finite, got {value}")]
    NotNonNegativeFinite {
        /// Name of the field, as spelled in the configuration.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A value that must be finite (any sign) was NaN or infinite.
    #[error("{field}: must be finite, got {value}")]
    NotFinite {
        /// Name of the argument or field.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A step response without samples.
    #[error("step response: no samples")]
    EmptyResponse,
    /// Times and outputs of a step response differ in length.
    #[error("step response: {times} times but {outputs} outputs")]
    LengthMismatch {
        /// Number of time stamps.
        times: usize,
        /// Number of outputs.
        outputs: usize,
    },
    /// Sample times that are not finite and strictly increasing.
    #[error("times: must be finite and strictly increasing, got {value} at index {index}")]
    InvalidTimes {
        /// Index of the first offending time stamp.
        index: usize,
        /// The offending time stamp, s.
        value: f64,
    },
}

/// Checks `value > 0` and finite.
pub(crate) fn positive_finite(field: &'static str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ControlError::NotPositiveFinite { field, value })
    }
}

/// Checks `value >= 0` and finite.
pub(crate) fn non_negative_finite(field: &'static str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::NotNonNegativeFinite { field, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_lowercase_and_name_field_and_value() {
        assert_eq!(
            positive_finite("kp", -1.0).unwrap_err().to_string(),
            "kp: must be positive and finite, got -1"
        );
        assert_eq!(
            non_negative_finite("kd", f64::NAN).unwrap_err().to_string(),
            "kd: must be non-negative and finite, got NaN"
        );
        assert_eq!(
            ControlError::LengthMismatch {
                times: 3,
                outputs: 4
            }
            .to_string(),
            "step response: 3 times but 4 outputs"
        );
        assert_eq!(
            ControlError::InvalidTimes {
                index: 2,
                value: 0.1
            }
            .to_string(),
            "times: must be finite and strictly increasing, got 0.1 at index 2"
        );
    }
}
