// End-to-end: DICOM series written at test time by GDCM's writer (slice by slice, as a scanner's export
// is) and by pydicom, rendered against the same voxels as NIfTI and raw files: bit-identical images; and
// broken series (a missing slice, two slices at one place, a gantry tilt, two series in one folder)
// refused with exit 2, naming the folder and the slices.
#include <gdcmAttribute.h>
#include <gdcmImage.h>
#include <gdcmImageWriter.h>
#include <gdcmReader.h>
#include <gdcmWriter.h>

#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "e2e/cli_support.h"

namespace volcast::e2e {
namespace {

constexpr int kX = 20, kY = 16, kZ = 12;
constexpr double kColumnSpacing = 1.5, kRowSpacing = 2.0, kSliceSpacing = 2.5;

std::vector<std::int16_t> ramp() {
    std::vector<std::int16_t> v;
    for (int k = 0; k < kZ; ++k)
        for (int j = 0; j < kY; ++j)
            for (int i = 0; i < kX; ++i) v.push_back(std::int16_t((i * 7 + j * 3 + k * 11) % 300 - 50));
    return v;
}

struct SliceGeometry {
    double position[3];
    std::string series = "1.2.826.0.1.3680043.10.1234.1";
    double slope = 1.0, intercept = 100.0;
};

// One CT slice of `voxels`' slice k (x along a row, y down the columns), patient axes as voxel axes.
void write_slice(const fs::path& file, const std::vector<std::int16_t>& voxels, int k, const SliceGeometry& g) {
    gdcm::ImageWriter writer;
    gdcm::Image& image = writer.GetImage();
    image.SetNumberOfDimensions(2);
    const unsigned dims[2] = {kX, kY};
    image.SetDimensions(dims);
    image.SetPixelFormat(gdcm::PixelFormat::INT16);
    image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    image.SetOrigin(g.position);
    const double cosines[6] = {1, 0, 0, 0, 1, 0};
    image.SetDirectionCosines(cosines);
    image.SetSpacing(0, kColumnSpacing);
    image.SetSpacing(1, kRowSpacing);
    image.SetSpacing(2, kSliceSpacing);
    image.SetSlope(g.slope);
    image.SetIntercept(g.intercept);
    gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
    pixels.SetByteValue(reinterpret_cast<const char*>(voxels.data() + std::size_t(k) * kX * kY), kX * kY * 2);
    image.SetDataElement(pixels);
    gdcm::DataSet& ds = writer.GetFile().GetDataSet();
    gdcm::Attribute<0x0008, 0x0016> sop_class;
    sop_class.SetValue(gdcm::MediaStorage::GetMSString(gdcm::MediaStorage::CTImageStorage));
    ds.Replace(sop_class.GetAsDataElement());
    gdcm::Attribute<0x0020, 0x000e> series;
    series.SetValue(g.series);
    ds.Replace(series.GetAsDataElement());
    writer.SetFileName(file.c_str());
    ASSERT_TRUE(writer.Write()) << file;
    // A 2-D image's writer keeps only x and y of its origin: the slice's z is set in the file after.
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    ASSERT_TRUE(reader.Read()) << file;
    gdcm::Attribute<0x0020, 0x0032> position;
    for (unsigned i = 0; i < 3; ++i) position.SetValue(g.position[i], i);
    reader.GetFile().GetDataSet().Replace(position.GetAsDataElement());
    gdcm::Writer rewrite;
    rewrite.SetFile(reader.GetFile());
    rewrite.SetFileName(file.c_str());
    ASSERT_TRUE(rewrite.Write()) << file;
}

class Dicom : public Cli {
protected:
    // The series in `folder`, slice k at z = kSliceSpacing k (plus `shift(k)` in y), files named so that
    // their order is not the slices' order.
    void write_series(const std::string& folder, const std::function<double(int)>& shift = {},
                      const SliceGeometry& base = {}) {
        fs::create_directories(dir_ / folder);
        const std::vector<std::int16_t> voxels = ramp();
        for (int k = 0; k < kZ; ++k) {
            SliceGeometry g = base;
            g.position[0] = -10.0;
            g.position[1] = 7.0 + (shift ? shift(k) : 0.0);
            g.position[2] = 30.0 + kSliceSpacing * k;
            write_slice(dir_ / folder / ("IM" + std::to_string((k * 5) % kZ)), voxels, k, g);
        }
    }
    std::vector<float> render(const std::string& volume) {
        return render_frame(R"({"volume": )" + volume + R"(,
          "transfer_function": {"points": [[50, 0, 0, 0, 0], [200, 1, 0.5, 0.2, 0.3], [349, 1, 1, 1, 0.9]], "opacity_unit": 4},
          "camera": {"frame": "auto", "view": "iso"}, "render": {"width": 32, "height": 24},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})",
                            32, 24);
    }
};

TEST_F(Dicom, ASeriesRendersAsTheSameVoxelsInANiftiAndMirroredAsItsFrameSays) {
    write_series("ct");
    // The same stored numbers and rescale as a NIfTI (scl_slope 1, scl_inter 100), placed in voxel axes.
    const auto write_nifti = [&](const std::string& name, const std::vector<std::int16_t>& voxels) {
        write_nifti_int16(dir_ / name, kX, kY, kZ, 1.0f, voxels);
        std::fstream f(dir_ / name, std::ios::binary | std::ios::in | std::ios::out);
        const float pixdim[3] = {float(kColumnSpacing), float(kRowSpacing), float(kSliceSpacing)};
        f.seekp(80);
        f.write(reinterpret_cast<const char*>(pixdim), sizeof pixdim);
        const float inter = 100.0f;
        f.seekp(116);
        f.write(reinterpret_cast<const char*>(&inter), sizeof inter);
    };
    write_nifti("ct.nii", ramp());
    const std::vector<float> nifti = render(R"({"file": "ct.nii"})");
    ASSERT_FALSE(nifti.empty());
    EXPECT_EQ(render(R"({"file": "ct", "placement": "centred"})"), nifti) << "the folder";
    EXPECT_EQ(render(R"({"file": "ct/IM3", "placement": "centred"})"), nifti) << "one file of the series";

    // Its frame is LPS along the voxel axes: placed, x and y run reversed in the world (RAS).
    std::vector<std::int16_t> flipped(ramp().size());
    const std::vector<std::int16_t> voxels = ramp();
    for (int k = 0; k < kZ; ++k)
        for (int j = 0; j < kY; ++j)
            for (int i = 0; i < kX; ++i)
                flipped[std::size_t((kX - 1 - i) + kX * ((kY - 1 - j) + kY * k))] =
                    voxels[std::size_t(i + kX * (j + kY * k))];
    write_nifti("flipped.nii", flipped);
    const std::vector<float> placed = render(R"({"file": "ct"})");
    EXPECT_EQ(placed, render(R"({"file": "flipped.nii"})"));
    EXPECT_NE(placed, nifti);

    const CliResult info = run("info " + (dir_ / "ct").string());
    EXPECT_NE(info.output.find("DICOM, 20x16x12 int16, spacing 1.5 x 2 x 2.5"), std::string::npos) << info.output;
    EXPECT_NE(info.output.find("orientation LPS"), std::string::npos) << info.output;
    // Voxel 0 at the first slice's position, LPS (-10, 7, 30); the box's centre the LPS axes' half spans on.
    EXPECT_NE(info.output.find("the box centred at [-4.25, -22, 43.75], voxel 0 at [10, -7, 30]"), std::string::npos)
        << info.output;
}

// A sagittal MR series written by pydicom (Debian's python3-pydicom), a writer independent of GDCM, which
// volcast reads through: rows toward posterior, columns downward, slices toward the subject's right,
// non-square pixels, files named out of order. Also the same voxels, brought to RAS by hand, as raw.
constexpr const char* kPydicomWriter = R"PY(
import sys, numpy as np, pydicom
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, MRImageStorage, generate_uid
out = sys.argv[1]
ni, nj, nk = 18, 14, 10                      # along a row, down the columns, across the slices
i, j, k = np.meshgrid(np.arange(ni), np.arange(nj), np.arange(nk), indexing="ij")
v = ((i * 13 + j * 5 + k * 17) % 400 + 20).astype(np.uint16)
row_spacing, column_spacing, slice_spacing = 1.25, 0.75, 2.0
first = np.array([40.0, -20.0, 35.0])         # LPS, slice 0's first pixel
normal = np.array([-1.0, 0.0, 0.0])          # (0, 1, 0) x (0, 0, -1): toward the subject's right
def series(folder, slope, intercept, uid):
    for n in range(nk):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = MRImageStorage
        meta.MediaStorageSOPInstanceUID = generate_uid()
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = Dataset()
        ds.file_meta = meta
        ds.is_little_endian, ds.is_implicit_VR = True, False
        ds.SOPClassUID, ds.SOPInstanceUID = MRImageStorage, meta.MediaStorageSOPInstanceUID
        ds.Modality, ds.PatientName, ds.PatientID = "MR", "Phantom", "1"
        ds.StudyInstanceUID, ds.SeriesInstanceUID = "1.2.826.0.1.3680043.10.99.1", uid
        ds.InstanceNumber = n + 1
        ds.Rows, ds.Columns = nj, ni
        ds.PixelSpacing = [row_spacing, column_spacing]
        ds.SliceThickness = slice_spacing
        ds.ImageOrientationPatient = [0, 1, 0, 0, 0, -1]
        ds.ImagePositionPatient = list(first + slice_spacing * n * normal)
        ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
        ds.RescaleSlope, ds.RescaleIntercept = slope, intercept
        ds.PixelData = np.ascontiguousarray(v[:, :, n].T).astype("<u2").tobytes()
        ds.save_as(f"{out}/{folder}/slice-{(n * 7) % nk:02d}", write_like_original=False)
import os
for folder in ("mr", "scaled"):
    os.makedirs(f"{out}/{folder}")
series("mr", 1, 0, "1.2.826.0.1.3680043.10.99.2")
series("scaled", 2, -7, "1.2.826.0.1.3680043.10.99.3")
# RAS: x (right) along the slices, y (anterior) against the rows' direction, z (superior) up the columns.
world = v[::-1, ::-1, :].transpose(2, 0, 1)  # [x, y, z] = v[ni-1-y, nj-1-z, x]
world.T.astype("<u2").tofile(f"{out}/world.raw")  # x fastest
centre_lps = first + slice_spacing * (nk - 1) / 2 * normal + \
    np.array([0, column_spacing * (ni - 1) / 2, -row_spacing * (nj - 1) / 2])
with open(f"{out}/centre.txt", "w") as f:
    f.write("the box centred at [%g, %g, %g]" % (-centre_lps[0], -centre_lps[1], centre_lps[2]))
)PY";

TEST_F(Dicom, ASeriesWrittenByPydicomIsPlacedAsItsHeadersSay) {
    write("pydicom_writer.py", kPydicomWriter);
    const int code = std::system(
        ("/usr/bin/python3 " + (dir_ / "pydicom_writer.py").string() + " " + dir_.string() + " 2>&1").c_str());
    ASSERT_EQ(code, 0) << "pydicom writer (python3-pydicom, scripts/debian-packages.txt)";
    const std::vector<float> placed = render(R"({"file": "mr"})");
    ASSERT_FALSE(placed.empty());
    EXPECT_EQ(placed, render(R"({"file": "world.raw", "dims": [10, 18, 14], "type": "uint16",
                                 "spacing": [2, 0.75, 1.25]})"));
    EXPECT_NE(placed, render(R"({"file": "mr", "placement": "centred"})")) << "the frame shows";

    const CliResult info = run("info " + (dir_ / "mr").string());
    EXPECT_NE(info.output.find("DICOM, 18x14x10 uint16, spacing 0.75 x 1.25 x 2"), std::string::npos) << info.output;
    EXPECT_NE(info.output.find("orientation PIR"), std::string::npos) << info.output;
    std::ifstream centre(dir_ / "centre.txt");
    const std::string want((std::istreambuf_iterator<char>(centre)), std::istreambuf_iterator<char>());
    EXPECT_NE(info.output.find(want), std::string::npos) << want << "\n" << info.output;
    // Rescale Slope 2 and Intercept -7 (0028,1053/1052) make the data units: 2 (20 .. 419) - 7.
    const CliResult scaled = run("info " + (dir_ / "scaled").string());
    EXPECT_NE(scaled.output.find("values 33 .. 831"), std::string::npos) << scaled.output;
}

TEST_F(Dicom, BrokenSeriesAreRefusedNamingTheSlices) {
    write_series("gap");
    fs::remove(dir_ / "gap" / ("IM" + std::to_string((6 * 5) % kZ)));  // slice 6
    expect_volume_refused(R"({"file": "gap"})", "uneven slice spacing: 5 mm from IM1 to IM11, 2.5 mm elsewhere");

    write_series("tilt", [](int k) { return 0.4 * k; });  // each slice 0.4 mm further along y
    expect_volume_refused(R"({"file": "tilt"})", "the slices are sheared");

    write_series("two");
    SliceGeometry other;
    other.series = "1.2.826.0.1.3680043.10.1234.2";
    other.position[0] = 0, other.position[1] = 0, other.position[2] = 0;
    write_slice(dir_ / "two" / "other", ramp(), 0, other);
    expect_volume_refused(R"({"file": "two"})", "the folder holds 2 DICOM series; name one file");
    // One file of either names its own series: the lone slice of the second is too few.
    expect_volume_refused(R"({"file": "two/other"})", "the series has one slice");

    write_series("same");
    SliceGeometry twin;
    twin.position[0] = -10, twin.position[1] = 7, twin.position[2] = 30 + kSliceSpacing * 4;
    write_slice(dir_ / "same" / "twin", ramp(), 4, twin);
    expect_volume_refused(R"({"file": "same"})", "lie at the same position");

    // A file meta element cut short: GDCM's parser asserts on it, which must not take volcast down.
    {
        std::string bytes(128, '\0');
        bytes += "DICM";
        bytes += std::string(
                     "\x02\x00\x10\x00UI\x04\x00"
                     "1.2",
                     11) +
                 '\0';
        write("cut.dcm", bytes);
    }
    expect_volume_refused(R"({"file": "cut.dcm"})", "cut.dcm: a malformed DICOM file");

    // Options a DICOM header answers are refused at their key.
    write_series("ok");
    expect_volume_refused(R"({"file": "ok", "spacing": [1, 1, 1]})", "come from the DICOM headers");
}

}  // namespace
}  // namespace volcast::e2e
