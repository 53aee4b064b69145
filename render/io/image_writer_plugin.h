// The C interface between the render library and its OpenImageIO writer plugin
// (render/oiio_plugin, built as the module libdqpose_oiio.so next to the executables in the
// build tree and installed as <prefix>/lib/dqpose/libdqpose_oiio.so; render/io/writer_plugin.cpp
// says where it is looked for).
//
// Why a plugin: Debian's OpenImageIO pulls in ~260 shared libraries, whose loading costs every
// process ~0.3 s of one core before main() even runs (measured: 0.25 s user + 0.1 s system for
// a program that only links OIIO). Loading the writer with dlopen on first use keeps that cost
// off every dqpose subcommand but `render`, and lets `render` load it on a background thread
// while it reads the trajectory, loads the mesh and renders the first frames.
#pragma once

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DQPOSE_WRITER_ABI 2

/// Receives the encoded file: returns 0, or non-zero to fail the job (the writer then returns 1).
typedef int (*DqposeWriteSinkFn)(void* context, const void* bytes, size_t size);

/// One image to encode. Pixels are tightly packed rows, top row first. The plugin opens no file:
/// it encodes in memory (OpenImageIO's IOProxy) and hands the bytes to `sink`, so the file
/// itself is written, checked and renamed by the caller (fusion::OutputFile).
typedef struct DqposeWriteJob {
  int abi;                /* DQPOSE_WRITER_ABI */
  const char* format;     /* OIIO format name: "png" or "openexr" */
  const char* path;       /* the file's name, for OpenImageIO's messages only */
  DqposeWriteSinkFn sink; /* called once with the whole encoded file */
  void* sink_context;
  int width, height, channels;
  int is_float; /* 0: uint8 samples, 1: float samples */
  const void* pixels;
  int unassociated_alpha;  /* the colour samples are not premultiplied by alpha */
  const char* color_space; /* oiio:ColorSpace */
  int png_compression;     /* zlib level, PNG only */
  int png_filter; /* libpng filter flags (e.g. 0x08 = none), PNG only; 0: libpng's choice */
  const char* compression; /* "compression" attribute, or NULL */
  const char* date_time;   /* "DateTime" attribute, or NULL */
} DqposeWriteJob;

/// Encodes one image and passes it to job->sink; returns 0 on success, else copies a message to
/// error[0..error_size) (an empty message when the sink refused the bytes).
typedef int (*DqposeWriteImageFn)(const DqposeWriteJob* job, char* error, size_t error_size);

#define DQPOSE_WRITE_IMAGE_SYMBOL "dqpose_write_image_v1"

/// The OpenImageIO version the plugin runs with: 10000 * major + 100 * minor + patch
/// (OIIO::openimageio_version()), for `dqpose --version`.
typedef int (*DqposeImageLibraryVersionFn)(void);

#define DQPOSE_IMAGE_LIBRARY_VERSION_SYMBOL "dqpose_image_library_version_v1"

#ifdef __cplusplus
}
#endif
