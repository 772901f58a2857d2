//! The MAT Level-5 reader (see the parent module for what it covers and why it is hand-written).
//!
//! Reading is two passes over the file's top-level elements: the first walks the tags only and
//! checks that every declared size fits in the file (so a truncated file fails at once, before
//! any decompression); the second decodes each variable. Positions are `usize` offsets into the
//! byte slice and every addition that involves a value from the file is checked.

use flate2::{Decompress, FlushDecompress, Status};

use super::{
    ByteOrder, MatClass, MatDataType, MatFile, MatHeader, MatVariable, ReadLimits, SkipReason,
    SkippedVariable,
};
use crate::error::{Error, Result};

const HEADER_BYTES: usize = 128;
const HDF5_SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";
const LOGICAL_FLAG: u32 = 0x02;
const COMPLEX_FLAG: u32 = 0x08;

/// Reads a MAT Level-5 file with the default [`ReadLimits`].
///
/// ```
/// let err = servolab::data::mat::read_mat(b"not a MAT-file").unwrap_err();
/// assert!(err.to_string().contains("not a MAT Level-5 file"));
/// ```
pub fn read_mat(bytes: &[u8]) -> Result<MatFile> {
    read_mat_with_limits(bytes, &ReadLimits::default())
}

/// Reads a MAT Level-5 file, enforcing `limits`.
///
/// ```
/// use servolab::data::mat::{read_mat_with_limits, ReadLimits};
/// let limits = ReadLimits { max_values: 10, ..ReadLimits::default() };
/// let big = servolab::data::mat::write_mat(
///     &[servolab::data::mat::MatVariable::double("x", vec![20, 1], vec![0.0; 20])],
///     Default::default(),
/// ).unwrap();
/// assert!(read_mat_with_limits(&big, &limits).is_err());
/// ```
pub fn read_mat_with_limits(bytes: &[u8], limits: &ReadLimits) -> Result<MatFile> {
    let header = read_header(bytes)?;
    let order = header.byte_order;
    let elements = scan_elements(bytes, order)?;
    let mut budget = Budget {
        decompressed_bytes: limits.max_decompressed_bytes,
        values: limits.max_values,
        limits: *limits,
    };
    let mut file = MatFile {
        header,
        variables: Vec::new(),
        skipped: Vec::new(),
    };
    for tag in elements {
        let parsed = match tag.data_type {
            MatDataType::Matrix => {
                let view = View::top_level(bytes, order);
                view.matrix(tag.data_start, tag.data_end, false, &mut budget)?
            }
            MatDataType::Compressed => compressed_variable(bytes, order, &tag, &mut budget)?,
            other => {
                return Err(Error::MalformedMat {
                    offset: tag.offset,
                    reason: format!(
                        "expected a variable (miMATRIX or miCOMPRESSED) but found {}",
                        other.mi_name()
                    ),
                });
            }
        };
        add(&mut file, parsed);
    }
    Ok(file)
}

/// Bytes still allowed under the [`ReadLimits`].
struct Budget {
    decompressed_bytes: usize,
    values: usize,
    limits: ReadLimits,
}

enum Parsed {
    Variable(MatVariable),
    Skipped(SkippedVariable),
}

/// Adds a parsed variable; an earlier one of the same name is moved to the skipped list as
/// superseded (scipy keeps the last, with a warning; so does servolab, with a note).
fn add(file: &mut MatFile, parsed: Parsed) {
    let name = match &parsed {
        Parsed::Variable(v) => v.name.clone(),
        Parsed::Skipped(s) => s.name.clone(),
    };
    if !name.is_empty() {
        if let Some(i) = file.variables.iter().position(|v| v.name == name) {
            let earlier = file.variables.remove(i);
            file.skipped.push(SkippedVariable {
                name: earlier.name,
                class: earlier.class,
                shape: earlier.shape,
                reason: SkipReason::Superseded,
            });
        }
        for s in &mut file.skipped {
            if s.name == name {
                s.reason = SkipReason::Superseded;
            }
        }
    }
    match parsed {
        Parsed::Variable(v) => file.variables.push(v),
        Parsed::Skipped(s) => file.skipped.push(s),
    }
}

// ---- Header ------------------------------------------------------------------------------------

fn read_header(bytes: &[u8]) -> Result<MatHeader> {
    if bytes.starts_with(HDF5_SIGNATURE)
        || bytes.get(512..520) == Some(HDF5_SIGNATURE)
        || bytes.starts_with(b"MATLAB 7.3 MAT-file")
    {
        return Err(Error::MatVersion73);
    }
    if bytes.starts_with(b"# Created by Octave") {
        return Err(Error::NotMatLevel5 {
            reason: "it is an Octave text file (the default format of Octave's save); in Octave \
                     load it and run save('-v7', 'data.mat', ...) to write a MAT-file"
                .into(),
        });
    }
    if bytes.len() < HEADER_BYTES {
        return Err(Error::NotMatLevel5 {
            reason: format!(
                "the file has {} bytes, fewer than the 128-byte header",
                bytes.len()
            ),
        });
    }
    let order = match &bytes[126..128] {
        b"IM" => ByteOrder::LittleEndian,
        b"MI" => ByteOrder::BigEndian,
        other => {
            return Err(Error::NotMatLevel5 {
                reason: format!(
                    "bytes 126-127 are {other:02x?}, not the endian indicator \"IM\" or \"MI\" \
                     (a MAT v4 file or another format?)"
                ),
            });
        }
    };
    let version = read_u16(&bytes[124..126], order);
    match version {
        0x0100 => {}
        0x0200 => return Err(Error::MatVersion73),
        other => {
            return Err(Error::NotMatLevel5 {
                reason: format!("the header's version is 0x{other:04x}, not 0x0100"),
            });
        }
    }
    let text = String::from_utf8_lossy(&bytes[..116])
        .trim_end_matches([' ', '\0'])
        .to_string();
    let offset_field = &bytes[116..124];
    let subsystem_offset = if offset_field.iter().all(|&b| b == 0 || b == b' ') {
        None
    } else {
        Some(read_u64(offset_field, order))
    };
    Ok(MatHeader {
        text,
        subsystem_offset,
        byte_order: order,
    })
}

// ---- Tags --------------------------------------------------------------------------------------

/// A decoded data-element tag.
#[derive(Debug, Clone, Copy)]
struct Tag {
    /// Where the tag starts.
    offset: usize,
    data_type: MatDataType,
    /// The data's first byte and one past its last.
    data_start: usize,
    data_end: usize,
    /// Where the next element starts (after padding).
    next: usize,
}

impl Tag {
    fn len(&self) -> usize {
        self.data_end - self.data_start
    }
}

/// Walks the top-level elements, checking that each fits in the file.
fn scan_elements(bytes: &[u8], order: ByteOrder) -> Result<Vec<Tag>> {
    let view = View::top_level(bytes, order);
    let mut tags = Vec::new();
    let mut pos = HEADER_BYTES;
    while pos < bytes.len() {
        let tag = view.tag(pos, bytes.len())?;
        pos = tag.next;
        tags.push(tag);
    }
    Ok(tags)
}

/// Bytes being parsed, with what is needed to say where an error is.
#[derive(Clone, Copy)]
struct View<'a> {
    bytes: &'a [u8],
    order: ByteOrder,
    /// For decompressed data: the file offset of its `miCOMPRESSED` element.
    compressed_at: Option<usize>,
}

impl<'a> View<'a> {
    fn top_level(bytes: &'a [u8], order: ByteOrder) -> Self {
        View {
            bytes,
            order,
            compressed_at: None,
        }
    }

    fn fail(&self, pos: usize, reason: impl Into<String>) -> Error {
        let reason = reason.into();
        match self.compressed_at {
            None => Error::MalformedMat {
                offset: pos,
                reason,
            },
            Some(element) => Error::MalformedMat {
                offset: element,
                reason: format!("{reason} (at byte {pos} of the decompressed variable)"),
            },
        }
    }

    fn u32_at(&self, pos: usize) -> u32 {
        read_u32(&self.bytes[pos..pos + 4], self.order)
    }

    /// Reads the tag at `pos` of an element that must end by `limit`.
    fn tag(&self, pos: usize, limit: usize) -> Result<Tag> {
        let remaining = limit.saturating_sub(pos);
        if remaining < 8 {
            return Err(self.fail(
                pos,
                format!("a data element tag needs 8 bytes but {remaining} remain (truncated?)"),
            ));
        }
        let first = self.u32_at(pos);
        let small_bytes = (first >> 16) as usize;
        let (code, data_start, len) = if small_bytes != 0 {
            if small_bytes > 4 {
                return Err(self.fail(
                    pos,
                    format!("a small data element declares {small_bytes} bytes; at most 4 fit"),
                ));
            }
            (first & 0xffff, pos + 4, small_bytes)
        } else {
            (first, pos + 8, self.u32_at(pos + 4) as usize)
        };
        let data_type = MatDataType::from_code(code)
            .ok_or_else(|| self.fail(pos, format!("unknown data type code {code}")))?;
        let data_end = data_start
            .checked_add(len)
            .filter(|&end| end <= limit)
            .ok_or_else(|| {
                self.fail(
                    pos,
                    format!(
                        "a {} element declares {len} bytes but only {} remain (truncated?)",
                        data_type.mi_name(),
                        limit - data_start
                    ),
                )
            })?;
        let next = if small_bytes != 0 {
            pos + 8
        } else if data_type == MatDataType::Compressed {
            data_end // miCOMPRESSED elements are not padded
        } else {
            let padded = data_end.checked_add((8 - len % 8) % 8);
            padded.filter(|&p| p <= limit).ok_or_else(|| {
                self.fail(
                    pos,
                    "the padding after the element is missing (truncated?)".to_string(),
                )
            })?
        };
        Ok(Tag {
            offset: pos,
            data_type,
            data_start,
            data_end,
            next,
        })
    }

    /// Parses the contents of an `miMATRIX` element, `start..end`.
    fn matrix(
        &self,
        start: usize,
        end: usize,
        compressed: bool,
        budget: &mut Budget,
    ) -> Result<Parsed> {
        if start == end {
            // An empty miMATRIX stands for an empty array with no name (cell contents).
            return Ok(Parsed::Skipped(SkippedVariable {
                name: String::new(),
                class: MatClass::Double,
                shape: vec![0, 0],
                reason: SkipReason::Unnamed,
            }));
        }
        let (flags_tag, class, bits) = self.array_flags(start, end)?;
        if class == MatClass::Opaque {
            // MATLAB's objects (string, table, datetime, …): a name, the type system and the
            // class name, then the object's own data; no dimensions. Skipped, like char.
            let name_tag = self.tag(flags_tag.next, end)?;
            return Ok(Parsed::Skipped(SkippedVariable {
                name: self.name(&name_tag)?,
                class,
                shape: Vec::new(),
                reason: SkipReason::NotNumeric,
            }));
        }
        let dims_tag = self.tag(flags_tag.next, end)?;
        let shape = self.dimensions(&dims_tag)?;
        let name_tag = self.tag(dims_tag.next, end)?;
        let name = self.name(&name_tag)?;
        let skip = |reason| {
            Ok(Parsed::Skipped(SkippedVariable {
                name: name.clone(),
                class,
                shape: shape.clone(),
                reason,
            }))
        };
        if let Some(reason) = skip_reason(&name, class, bits) {
            return skip(reason);
        }
        let real_tag = self.tag(name_tag.next, end)?;
        if real_tag.next != end {
            return Err(self.fail(
                real_tag.next,
                format!("variable '{name}' has data after its real part but is not complex"),
            ));
        }
        let count = element_count(&shape)
            .ok_or_else(|| self.fail(dims_tag.offset, "the dimensions' product overflows"))?;
        let (values, rounded_values) = self.numeric(&real_tag, &name, count, budget)?;
        Ok(Parsed::Variable(MatVariable {
            name,
            class,
            shape,
            values,
            storage: real_tag.data_type,
            compressed,
            rounded_values,
        }))
    }

    /// Reads the array flags that open an `miMATRIX` at `start`: their tag, the class and the
    /// flag bits (complex, logical).
    fn array_flags(&self, start: usize, end: usize) -> Result<(Tag, MatClass, u32)> {
        let flags_tag = self.tag(start, end)?;
        if flags_tag.data_type != MatDataType::Uint32 || flags_tag.len() != 8 {
            return Err(self.fail(
                start,
                format!(
                    "the array flags must be 8 bytes of miUINT32, not {} bytes of {}",
                    flags_tag.len(),
                    flags_tag.data_type.mi_name()
                ),
            ));
        }
        let flags = self.u32_at(flags_tag.data_start);
        let class_code = (flags & 0xff) as u8;
        let class = MatClass::from_code(class_code)
            .ok_or_else(|| self.fail(start, format!("unknown array class {class_code}")))?;
        let bits = (flags >> 8) & 0xff;
        Ok((flags_tag, class, bits))
    }

    fn dimensions(&self, tag: &Tag) -> Result<Vec<usize>> {
        if tag.data_type != MatDataType::Int32 || !tag.len().is_multiple_of(4) || tag.len() < 8 {
            return Err(self.fail(
                tag.offset,
                format!(
                    "the dimensions must be at least two miINT32 values, not {} bytes of {}",
                    tag.len(),
                    tag.data_type.mi_name()
                ),
            ));
        }
        (tag.data_start..tag.data_end)
            .step_by(4)
            .map(|p| {
                let d = self.u32_at(p) as i32;
                usize::try_from(d).map_err(|_| self.fail(p, format!("dimension {d} is negative")))
            })
            .collect()
    }

    fn name(&self, tag: &Tag) -> Result<String> {
        match tag.data_type {
            MatDataType::Int8 | MatDataType::Uint8 | MatDataType::Utf8 => Ok(
                String::from_utf8_lossy(&self.bytes[tag.data_start..tag.data_end])
                    .trim_end_matches('\0')
                    .to_string(),
            ),
            other => Err(self.fail(
                tag.offset,
                format!(
                    "the array name must be miINT8 text, not {}",
                    other.mi_name()
                ),
            )),
        }
    }

    /// Converts the real part to f64 after checking that it holds exactly `count` values.
    fn numeric(
        &self,
        tag: &Tag,
        name: &str,
        count: usize,
        budget: &mut Budget,
    ) -> Result<(Vec<f64>, usize)> {
        let size = tag.data_type.numeric_size().ok_or_else(|| {
            self.fail(
                tag.offset,
                format!(
                    "variable '{name}' stores its values as {}, not a numeric type",
                    tag.data_type.mi_name()
                ),
            )
        })?;
        let len = tag.len();
        if !len.is_multiple_of(size) || len / size != count {
            return Err(self.fail(
                tag.offset,
                format!(
                    "variable '{name}' holds {len} bytes of {} ({} values) but its dimensions \
                     need {count}",
                    tag.data_type.mi_name(),
                    len as f64 / size as f64
                ),
            ));
        }
        budget.values = budget
            .values
            .checked_sub(count)
            .ok_or(Error::MatLimitExceeded {
                what: format!("the numeric variables up to '{name}'"),
                size: (budget.limits.max_values - budget.values + count) as u64 * 8,
                limit: budget.limits.max_values as u64 * 8,
            })?;
        Ok(convert(
            &self.bytes[tag.data_start..tag.data_end],
            tag.data_type,
            self.order,
        ))
    }
}

fn element_count(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d))
}

// ---- Compressed variables ----------------------------------------------------------------------

fn compressed_variable(
    bytes: &[u8],
    order: ByteOrder,
    tag: &Tag,
    budget: &mut Budget,
) -> Result<Parsed> {
    let data = inflate(&bytes[tag.data_start..tag.data_end], tag.offset, budget)?;
    let view = View {
        bytes: &data,
        order,
        compressed_at: Some(tag.offset),
    };
    let inner = view.tag(0, data.len())?;
    if inner.data_type != MatDataType::Matrix {
        return Err(view.fail(
            0,
            format!(
                "a compressed element must hold an miMATRIX, not {}",
                inner.data_type.mi_name()
            ),
        ));
    }
    if inner.next != data.len() {
        return Err(view.fail(
            inner.next,
            format!(
                "{} bytes follow the variable inside the compressed element",
                data.len() - inner.next
            ),
        ));
    }
    view.matrix(inner.data_start, inner.data_end, true, budget)
}

/// Decompresses one zlib stream, which must end exactly at the end of `input`, allocating no
/// more than the remaining budget.
fn inflate(input: &[u8], offset: usize, budget: &mut Budget) -> Result<Vec<u8>> {
    let malformed = |reason: String| Error::MalformedMat { offset, reason };
    let over_cap = || Error::MatLimitExceeded {
        what: "decompressing the file's variables".into(),
        size: budget.limits.max_decompressed_bytes as u64 + 1,
        limit: budget.limits.max_decompressed_bytes as u64,
    };
    let mut decoder = Decompress::new(true);
    let mut out: Vec<u8> = Vec::new();
    loop {
        if out.len() == out.capacity() {
            let room = budget.decompressed_bytes.saturating_sub(out.len());
            if room == 0 {
                return Err(over_cap());
            }
            out.reserve_exact(room.min(out.len().max(input.len().saturating_mul(4)).max(4096)));
        }
        let consumed = decoder.total_in() as usize;
        let produced = out.len();
        let status = decoder
            .decompress_vec(&input[consumed..], &mut out, FlushDecompress::None)
            .map_err(|e| malformed(format!("the compressed data is corrupt ({e})")))?;
        if status == Status::StreamEnd {
            break;
        }
        let stalled = decoder.total_in() as usize == consumed && out.len() == produced;
        if stalled && out.len() < out.capacity() {
            return Err(malformed(
                "the compressed data ends before its zlib stream does (truncated?)".into(),
            ));
        }
    }
    let used = decoder.total_in() as usize;
    if used != input.len() {
        return Err(malformed(format!(
            "{} bytes follow the end of the zlib stream inside its element",
            input.len() - used
        )));
    }
    budget.decompressed_bytes = budget
        .decompressed_bytes
        .checked_sub(out.len())
        .ok_or_else(over_cap)?;
    Ok(out)
}

// ---- Numbers -----------------------------------------------------------------------------------

fn read_u16(b: &[u8], order: ByteOrder) -> u16 {
    let a = [b[0], b[1]];
    match order {
        ByteOrder::LittleEndian => u16::from_le_bytes(a),
        ByteOrder::BigEndian => u16::from_be_bytes(a),
    }
}

fn read_u32(b: &[u8], order: ByteOrder) -> u32 {
    let a = [b[0], b[1], b[2], b[3]];
    match order {
        ByteOrder::LittleEndian => u32::from_le_bytes(a),
        ByteOrder::BigEndian => u32::from_be_bytes(a),
    }
}

fn read_u64(b: &[u8], order: ByteOrder) -> u64 {
    let a = [b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]];
    match order {
        ByteOrder::LittleEndian => u64::from_le_bytes(a),
        ByteOrder::BigEndian => u64::from_be_bytes(a),
    }
}

/// Converts `bytes` of numeric type `ty` to f64; returns the values and how many were rounded.
fn convert(bytes: &[u8], ty: MatDataType, order: ByteOrder) -> (Vec<f64>, usize) {
    macro_rules! each {
        ($t:ty, $n:expr, $f:expr) => {
            bytes
                .chunks_exact($n)
                .map(|c| {
                    let a: [u8; $n] = c.try_into().expect("chunks_exact gives $n bytes");
                    let v = match order {
                        ByteOrder::LittleEndian => <$t>::from_le_bytes(a),
                        ByteOrder::BigEndian => <$t>::from_be_bytes(a),
                    };
                    $f(v)
                })
                .collect::<Vec<f64>>()
        };
    }
    let exact = |values: Vec<f64>| (values, 0);
    match ty {
        MatDataType::Int8 => exact(each!(i8, 1, f64::from)),
        MatDataType::Uint8 => exact(each!(u8, 1, f64::from)),
        MatDataType::Int16 => exact(each!(i16, 2, f64::from)),
        MatDataType::Uint16 => exact(each!(u16, 2, f64::from)),
        MatDataType::Int32 => exact(each!(i32, 4, f64::from)),
        MatDataType::Uint32 => exact(each!(u32, 4, f64::from)),
        MatDataType::Single => exact(each!(f32, 4, f64::from)),
        MatDataType::Double => exact(each!(f64, 8, |v| v)),
        MatDataType::Int64 => {
            let mut rounded = 0;
            let values = each!(i64, 8, |v: i64| {
                let x = v as f64; // nearest double, ties to even
                rounded += usize::from(x as i128 != i128::from(v));
                x
            });
            (values, rounded)
        }
        MatDataType::Uint64 => {
            let mut rounded = 0;
            let values = each!(u64, 8, |v: u64| {
                let x = v as f64;
                rounded += usize::from(x as u128 != u128::from(v));
                x
            });
            (values, rounded)
        }
        // Callers pass numeric types only (numeric_size() is Some).
        _ => (Vec::new(), 0),
    }
}

/// Why a named array is skipped rather than read: no name, sparse, not numeric, complex or
/// logical; `None` for a real numeric array.
fn skip_reason(name: &str, class: MatClass, bits: u32) -> Option<SkipReason> {
    if name.is_empty() {
        Some(SkipReason::Unnamed)
    } else if class == MatClass::Sparse {
        Some(SkipReason::Sparse)
    } else if !class.is_numeric() {
        Some(SkipReason::NotNumeric)
    } else if bits & COMPLEX_FLAG != 0 {
        Some(SkipReason::Complex)
    } else if bits & LOGICAL_FLAG != 0 {
        Some(SkipReason::Logical)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixty_four_bit_integers_round_to_nearest_and_are_counted() {
        let values: [i64; 4] = [-(1 << 53), (1 << 53) + 1, i64::MAX, i64::MIN];
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let (x, rounded) = convert(&bytes, MatDataType::Int64, ByteOrder::LittleEndian);
        // 2^53 + 1 ties between 2^53 and 2^53 + 2 and goes to the even 2^53; i64::MAX rounds
        // up to 2^63; i64::MIN = -2^63 is exact.
        let two_63 = 2f64.powi(63);
        assert_eq!(x, vec![-(2f64.powi(53)), 2f64.powi(53), two_63, -two_63]);
        assert_eq!(rounded, 2);
        let (x, rounded) = convert(
            &u64::MAX.to_be_bytes(),
            MatDataType::Uint64,
            ByteOrder::BigEndian,
        );
        assert_eq!((x, rounded), (vec![18446744073709551616.0], 1));
    }

    #[test]
    fn small_element_tags_are_decoded_in_both_byte_orders() {
        // miINT8 name "ab" in the small format, little- and big-endian.
        let le = [2, 0, 2, 0, b'a', b'b', 0, 0];
        let be = [0, 2, 0, 1, b'a', b'b', 0, 0];
        for (bytes, order, code) in [
            (le, ByteOrder::LittleEndian, MatDataType::Uint8),
            (be, ByteOrder::BigEndian, MatDataType::Int8),
        ] {
            let view = View::top_level(&bytes, order);
            let tag = view.tag(0, 8).unwrap();
            assert_eq!(
                (tag.data_type, tag.data_start, tag.data_end, tag.next),
                (code, 4, 6, 8)
            );
            assert_eq!(view.name(&tag).unwrap(), "ab");
        }
    }
}
