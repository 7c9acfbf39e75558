/**
 * @class   vtkOpenDXReader
 * @brief   Reads a regular grid of an OpenDX native (.dx) file into vtkImageData.
 *
 * OpenDX (IBM Visualization Data Explorer) stores a field as objects: an `array` of
 * values, `gridpositions` (counts, an origin and one delta vector per axis) and
 * `gridconnections`, tied together by a `field` object with the components "data",
 * "positions" and "connections". VTK has no reader for it; this one reads the subset that
 * regular-grid files use, such as the samples shipped with OpenDX (the storm simulation's
 * cloudwater.dx, the water molecule's electron density):
 *
 * - `object ID class array [type T] [category real] [rank 0|1] [shape K] items N
 *   [msb|lsb] [ascii|text|binary|ieee] data follows|OFFSET`, with T one of double, float
 *   (the default), int, uint, short, ushort, byte (signed), ubyte. `data follows`: the
 *   values start on the next line (ASCII numbers separated by white space, or raw bytes);
 *   `data OFFSET`: at byte OFFSET of the data section, which starts after the header's
 *   `end` line. Binary values are in the byte order given (msb = big-endian, lsb =
 *   little-endian; default the machine's, as in OpenDX). The default format is ASCII.
 * - `object ID class gridpositions counts N0 [N1 [N2]]` with `origin` and `delta` lines.
 * - `object ID class gridconnections counts ...` (its counts must equal the positions').
 * - `object ID class field` with `component "NAME" [value] ID` lines.
 * - `attribute "NAME" string "VALUE"` (or `number V`) lines; "dep" says whether the data
 *   are per position (point data) or per connection (cell data); without it the item
 *   count decides.
 * - `#` starts a comment.
 *
 * The field read is the one named FieldName, or the first field of the file if FieldName
 * is empty (a file with one array and one gridpositions and no field object is read too).
 * The output's array is named after the field and is the active scalars (rank 1 arrays
 * become multi-component arrays); its type is the file's.
 *
 * Geometry: in OpenDX the last index of the counts varies fastest and the position of
 * index (i0, i1, i2) is origin + i0 delta0 + i1 delta1 + i2 delta2. Each delta of an axis
 * with more than one point must lie along one world axis, a different one per delta (the
 * axes may be permuted, as in cloudwater.dx, whose second delta is along z, and point in
 * either direction); the values are reordered so that the output vtkImageData, x fastest,
 * has exactly the file's point positions: spacing |delta|, origin the smallest corner.
 * An oblique grid (a delta with two non-zero components) is refused.
 *
 * Bad input has a defined output: a missing or unreadable file, a syntax error, an
 * unsupported object class or format (external `data file`, complex data, series,
 * irregular positions), inconsistent counts, items or dimensions, a truncated file or a
 * value that is not a number give one vtkErrorMacro that names the file, the line and
 * what is wrong, and an empty output (no points). Sizes are checked against the file's
 * length before anything is allocated, so a corrupt header cannot cause a huge
 * allocation.
 *
 * The whole file is read at once (the output is always the whole extent).
 */
#ifndef vtkOpenDXReader_h
#define vtkOpenDXReader_h

#include "VolumeOpticsModule.h" // for export macro
#include "vtkImageAlgorithm.h"

#include <memory> // for std::unique_ptr

class VOLUMEOPTICS_EXPORT vtkOpenDXReader : public vtkImageAlgorithm
{
public:
  static vtkOpenDXReader* New();
  vtkTypeMacro(vtkOpenDXReader, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** The .dx file. */
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  ///@{
  /** The field to read (its object name, e.g. "cloudwater"); empty (default): the first. */
  vtkSetStringMacro(FieldName);
  vtkGetStringMacro(FieldName);
  ///@}

  /**
   * 1 if the file's first header token (after comments) is `object`, as in every OpenDX
   * native file; 0 otherwise or if it cannot be opened. Reads at most the first 64 KiB.
   */
  static int CanReadFile(const char* fileName);

protected:
  vtkOpenDXReader();
  ~vtkOpenDXReader() override;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  char* FileName = nullptr;
  char* FieldName = nullptr;

private:
  vtkOpenDXReader(const vtkOpenDXReader&) = delete;
  void operator=(const vtkOpenDXReader&) = delete;

  struct Grid;
  /// The grid read by the last RequestInformation (null after an error).
  std::unique_ptr<Grid> Result;
};

#endif
