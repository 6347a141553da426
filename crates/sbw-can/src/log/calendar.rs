//! UTC calendar dates of Unix times, for the date headers of Vector ASC
//! and the `SYSTEMTIME` start and stop of Vector BLF.
//!
//! Howard Hinnant's `days_from_civil` / `civil_from_days` (proleptic
//! Gregorian calendar, exact for every date here), so that no date crate
//! is pulled in for two header fields.

/// A UTC date and time to the millisecond, as Windows' `SYSTEMTIME`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Civil {
    /// Year, e.g. 2026.
    pub year: u16,
    /// Month, 1..=12.
    pub month: u16,
    /// Day of the week, 0 = Sunday.
    pub weekday: u16,
    /// Day of the month, 1..=31.
    pub day: u16,
    /// Hour, 0..=23.
    pub hour: u16,
    /// Minute.
    pub minute: u16,
    /// Second.
    pub second: u16,
    /// Millisecond.
    pub millisecond: u16,
}

/// English day names, Sunday first (Vector's tools write English names).
pub const WEEKDAYS: [&str; 7] = ["Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"];
/// English month names.
pub const MONTHS: [&str; 12] = [
    "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
];

impl Civil {
    /// The date of `unix_ms` milliseconds since 1970-01-01 00:00 UTC
    /// (years up to 65535).
    #[must_use]
    pub fn from_unix_ms(unix_ms: u64) -> Civil {
        let days = (unix_ms / 86_400_000) as i64;
        let ms_of_day = unix_ms % 86_400_000;
        // civil_from_days
        let z = days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z - era * 146_097;
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
        let mp = (5 * doy + 2) / 153;
        let day = doy - (153 * mp + 2) / 5 + 1;
        let month = if mp < 10 { mp + 3 } else { mp - 9 };
        let year = yoe + era * 400 + i64::from(month <= 2);
        Civil {
            year: year as u16,
            month: month as u16,
            // 1970-01-01 was a Thursday.
            weekday: ((days + 4).rem_euclid(7)) as u16,
            day: day as u16,
            hour: (ms_of_day / 3_600_000) as u16,
            minute: (ms_of_day / 60_000 % 60) as u16,
            second: (ms_of_day / 1000 % 60) as u16,
            millisecond: (ms_of_day % 1000) as u16,
        }
    }

    /// Milliseconds since the Unix epoch, or `None` for a date that is not
    /// one (month 0, day 32, hour 24, …) or before 1970.
    #[must_use]
    pub fn to_unix_ms(&self) -> Option<u64> {
        let (y, m, d) = (
            i64::from(self.year),
            i64::from(self.month),
            i64::from(self.day),
        );
        let days_in_month = match m {
            1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
            4 | 6 | 9 | 11 => 30,
            2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
            2 => 28,
            _ => return None,
        };
        if d < 1
            || d > days_in_month
            || self.hour > 23
            || self.minute > 59
            || self.second > 59
            || self.millisecond > 999
        {
            return None;
        }
        // days_from_civil
        let y = if m <= 2 { y - 1 } else { y };
        let era = y.div_euclid(400);
        let yoe = y - era * 400;
        let mp = if m > 2 { m - 3 } else { m + 9 };
        let doy = (153 * mp + 2) / 5 + d - 1;
        let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
        let days = era * 146_097 + doe - 719_468;
        let ms = days * 86_400_000
            + i64::from(self.hour) * 3_600_000
            + i64::from(self.minute) * 60_000
            + i64::from(self.second) * 1000
            + i64::from(self.millisecond);
        u64::try_from(ms).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_dates_both_ways() {
        // 2026-12-23 23:27:52.123 UTC, a Wednesday (checked with `date -u -d @1798068472`).
        let ms = 1_798_068_472_123;
        let c = Civil::from_unix_ms(ms);
        assert_eq!(
            (
                c.year,
                c.month,
                c.day,
                c.hour,
                c.minute,
                c.second,
                c.millisecond
            ),
            (2026, 12, 23, 23, 27, 52, 123)
        );
        assert_eq!(WEEKDAYS[usize::from(c.weekday)], "Wed");
        assert_eq!(c.to_unix_ms(), Some(ms));
        let leap = Civil::from_unix_ms(951_782_400_000); // 2000-02-29
        assert_eq!((leap.year, leap.month, leap.day), (2000, 2, 29));
        assert_eq!(Civil::from_unix_ms(0).weekday, 4);
        for ms in (0..4_000_000_000_000u64).step_by(86_399_999_937) {
            assert_eq!(Civil::from_unix_ms(ms).to_unix_ms(), Some(ms));
        }
        let mut bad = c;
        bad.month = 13;
        assert_eq!(bad.to_unix_ms(), None);
    }
}
