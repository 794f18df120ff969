//! Tables written as Parquet or Arrow IPC: named float columns, one record batch per chunk of
//! rows (Parquet row groups of at most [`ROW_GROUP_BYTES`] of values).

use std::io::Write;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float32Array, Float64Array, RecordBatch};
use arrow_ipc::writer::{FileWriter, IpcWriteOptions, StreamWriter};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;

use crate::io::{Codec, Dtype, Element};

/// The most bytes of values a Parquet row group written holds (the writer keeps one in memory).
pub const ROW_GROUP_BYTES: usize = 64 << 20;

/// Where the bytes go.
type Out = std::io::BufWriter<Box<dyn Write + Send>>;

/// Which table format a [`ColumnSink`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(in crate::io) enum Table {
    Parquet,
    /// The IPC file format (`.arrow`, Feather v2).
    IpcFile,
    /// The IPC stream format (`.arrows`, a pipe).
    IpcStream,
}

/// The writer, made at the first rows (the codec may be set until then).
enum Writer {
    Pending(Out),
    Parquet(Box<ArrowWriter<Out>>),
    IpcFile(FileWriter<Out>),
    IpcStream(StreamWriter<Out>),
    Done,
}

/// A table of named float columns written a chunk of rows at a time.
pub(in crate::io) struct ColumnSink {
    table: Table,
    schema: SchemaRef,
    dtype: Dtype,
    codec: Option<Codec>,
    writer: Writer,
}

impl ColumnSink {
    /// A table of columns `header` (one per value of a row) of `dtype` written to `out`.
    pub(in crate::io) fn new(
        table: Table,
        out: Out,
        header: &[String],
        dtype: Dtype,
    ) -> Result<ColumnSink, String> {
        let data = match dtype {
            Dtype::F32 => DataType::Float32,
            Dtype::F64 => DataType::Float64,
        };
        let fields: Vec<Field> = header
            .iter()
            .map(|h| Field::new(h, data.clone(), false))
            .collect();
        Ok(ColumnSink {
            table,
            schema: Arc::new(Schema::new(fields)),
            dtype,
            codec: None,
            writer: Writer::Pending(out),
        })
    }

    /// The codec of the values (Parquet: snappy unless set; Arrow IPC: none unless set).
    ///
    /// # Errors
    /// Rows already written, or a codec the format does not have (snappy in Arrow IPC).
    pub(in crate::io) fn set_codec(&mut self, codec: Codec) -> Result<(), String> {
        if !matches!(self.writer, Writer::Pending(_)) {
            return Err("the codec must be set before the first rows".into());
        }
        if self.table != Table::Parquet && codec == Codec::Snappy {
            return Err(
                "Arrow IPC has no snappy codec: write it with zstd or lz4, or uncompressed".into(),
            );
        }
        self.codec = Some(codec);
        Ok(())
    }

    /// Starts the writer, which writes the schema.
    fn start(&mut self) -> Result<(), String> {
        if !matches!(self.writer, Writer::Pending(_)) {
            return Ok(());
        }
        let Writer::Pending(out) = std::mem::replace(&mut self.writer, Writer::Done) else {
            unreachable!("pending");
        };
        let width = self.schema.fields().len().max(1);
        let e = |e: &dyn std::fmt::Display| e.to_string();
        self.writer = match self.table {
            Table::Parquet => {
                let codec = match self.codec.unwrap_or(Codec::Snappy) {
                    Codec::None => Compression::UNCOMPRESSED,
                    Codec::Snappy => Compression::SNAPPY,
                    Codec::Zstd => Compression::ZSTD(ZstdLevel::default()),
                    Codec::Lz4 => Compression::LZ4_RAW,
                };
                let rows = (ROW_GROUP_BYTES / (width * self.dtype.size())).clamp(1 << 12, 1 << 20);
                let props = WriterProperties::builder()
                    .set_compression(codec)
                    .set_max_row_group_row_count(Some(rows))
                    // Measured floats rarely repeat: a dictionary would be built and dropped.
                    .set_dictionary_enabled(false)
                    .set_created_by(concat!("quatflux ", env!("CARGO_PKG_VERSION")).into())
                    .build();
                let w = ArrowWriter::try_new(out, self.schema.clone(), Some(props))
                    .map_err(|x| e(&x))?;
                Writer::Parquet(Box::new(w))
            }
            Table::IpcFile | Table::IpcStream => {
                let codec = match self.codec.unwrap_or(Codec::None) {
                    Codec::None => None,
                    Codec::Zstd => Some(arrow_ipc::CompressionType::ZSTD),
                    Codec::Lz4 => Some(arrow_ipc::CompressionType::LZ4_FRAME),
                    Codec::Snappy => unreachable!("refused by set_codec"),
                };
                let options = IpcWriteOptions::default()
                    .try_with_compression(codec)
                    .map_err(|x| e(&x))?;
                if self.table == Table::IpcFile {
                    let w = FileWriter::try_new_with_options(out, &self.schema, options)
                        .map_err(|x| e(&x))?;
                    Writer::IpcFile(w)
                } else {
                    let w = StreamWriter::try_new_with_options(out, &self.schema, options)
                        .map_err(|x| e(&x))?;
                    Writer::IpcStream(w)
                }
            }
        };
        Ok(())
    }

    /// Appends rows (one value per column each) of `T`, each value rounded once to the table's
    /// precision.
    ///
    /// # Errors
    /// A write failure.
    pub(in crate::io) fn write_as<T: Element>(&mut self, values: &[T]) -> Result<(), String> {
        self.start()?;
        let width = self.schema.fields().len();
        if width == 0 || values.is_empty() {
            return Ok(());
        }
        let columns: Vec<ArrayRef> = (0..width)
            .map(|j| -> ArrayRef {
                let column = values.iter().skip(j).step_by(width);
                match self.dtype {
                    Dtype::F32 => {
                        Arc::new(Float32Array::from_iter_values(column.map(|v| v.to_f32())))
                    }
                    Dtype::F64 => {
                        Arc::new(Float64Array::from_iter_values(column.map(|v| v.to_f64())))
                    }
                }
            })
            .collect();
        let batch =
            RecordBatch::try_new(self.schema.clone(), columns).map_err(|e| e.to_string())?;
        match &mut self.writer {
            Writer::Parquet(w) => w.write(&batch).map_err(|e| e.to_string()),
            Writer::IpcFile(w) => w.write(&batch).map_err(|e| e.to_string()),
            Writer::IpcStream(w) => w.write(&batch).map_err(|e| e.to_string()),
            Writer::Pending(_) | Writer::Done => unreachable!("started"),
        }
    }

    /// Completes the table (a Parquet footer, an IPC end marker and footer) and flushes it.
    ///
    /// # Errors
    /// A write failure.
    pub(in crate::io) fn finish(mut self) -> Result<(), String> {
        self.start()?;
        let e = |e: &dyn std::fmt::Display| e.to_string();
        let mut out = match self.writer {
            Writer::Parquet(w) => w.into_inner().map_err(|x| e(&x))?,
            Writer::IpcFile(w) => w.into_inner().map_err(|x| e(&x))?,
            Writer::IpcStream(w) => w.into_inner().map_err(|x| e(&x))?,
            Writer::Pending(_) | Writer::Done => unreachable!("started"),
        };
        out.flush().map_err(|x| e(&x))
    }
}
