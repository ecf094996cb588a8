#include "esvo/sim/rig.hpp"

#include "esvo/common/error.hpp"

namespace esvo::sim {
namespace {

SE3 se3_from_rows(const double (&m)[12]) {
  Mat4 T = Mat4::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) T(r, c) = m[r * 4 + c];
  }
  return SE3::from_matrix(T, 1e-5);
}

SO3 so3_from_rows(const double (&m)[9]) {
  Mat3 R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = m[r * 3 + c];
  }
  return SO3::from_matrix(R, 1e-5);
}

// DSEC zurich_city_04 frame cameras (cam1, cam2) and their extrinsics (from its cam_to_cam.yaml).
void set_dsec_frame_cameras(RigCalibration* c) {
  c->frame_left =
      CameraModel({1440, 1080}, {1181.383741471729, 1181.584495758384, 731.4413140971591, 569.488753527048},
                  DistortionModel::RadTan,
                  {-0.42267054201831794, 0.18152335365781755, 0.0006936532215634697, -0.0020442670887238566});
  c->frame_right =
      CameraModel({1440, 1080}, {1237.5362875669205, 1236.3059349249015, 704.4389029611749, 552.837406040087},
                  DistortionModel::RadTan,
                  {-0.420614165064426, 0.1778656658960768, 0.00032192125638733733, -0.0018398308361498126});
  c->T_10 = se3_from_rows({0.9997329831508507, 0.00994674446197701, 0.020857245142004693, -0.043722240320426424,
                           -0.01003579267550241, 0.999940949009329, 0.004169095789442527, 0.0010155694745410755,
                           -0.020814544570561252, -0.004377301558648307, 0.9997737713930034, -0.013372668558381158});
  c->T_21 = se3_from_rows({0.9998379578286035, -0.017926384876108554, 0.0016440226264295469, -0.5092603987305321,
                           0.017914084504235202, 0.9998135043384297, 0.007214022378586629, -0.0022179629729152214,
                           -0.0017730373650056029, -0.007183402242479184, 0.9999726271607238, 0.0042971588717280644});
  c->R_rect1 = so3_from_rows({0.9998858610925897, -0.013510711178262034, -0.006762061119800281, 0.013535205789223095,
                              0.9999019509726164, 0.0035897974036225495, 0.00671289739037555, -0.0036809135568848755,
                              0.9999706935125713});
  c->R_rect2 = so3_from_rows({0.9999549186435613, 0.004355066660708584, -0.008437658142469873, -0.0043857129882564705,
                              0.9999838412958616, -0.0036169972018049805, 0.008421769536922865, 0.0036538392895707874,
                              0.9999578607402978});
  c->K_rect_frames = {1150.8943600390282, 1150.8943600390282, 723.4334411621094, 572.102180480957};
  c->frame_rect_size = {1440, 1080};
}

RigCalibration mvsec_rig() {
  RigCalibration c;
  StereoRig& r = c.rig;
  r.left = CameraModel({346, 260}, {226.38018519795807, 226.15002947047415, 173.6470807871759, 133.73271487507847},
                       DistortionModel::Equidistant,
                       {-0.048031442223833355, 0.011330957517194437, -0.055378166304281135, 0.021500973881459395});
  r.right = CameraModel({346, 260}, {226.0181418548734, 225.7869434267677, 174.5433576736815, 124.21627572590607},
                        DistortionModel::Equidistant,
                        {-0.04846669832871334, 0.010092844338123635, -0.04293073765014637, 0.005194706897326005});
  r.T_right_left =
      se3_from_rows({0.9999285439274112, 0.011088072985503046, -0.004467849222081981, -0.09988137641750752,
                     -0.011042817783611191, 0.9998887260774646, 0.01002953830336461, -0.0003927067773089277,
                     0.004578560319692358, -0.009979483987103495, 0.9999397215256256, 1.8880107752680777e-06});
  r.R_rect_left = so3_from_rows({0.999877311526236, 0.015019439766575743, -0.004447282784398257, -0.014996983873604017,
                                 0.9998748347535599, 0.005040367172759556, 0.004522429630305261, -0.004973052949604937,
                                 0.9999774079320989});
  r.R_rect_right = so3_from_rows({0.9999922706537476, 0.003931701344419404, -1.890238450965101e-05,
                                  -0.003931746704476347, 0.9999797362744968, -0.005006836150689904,
                                  -7.83382948021244e-07, 0.0050068717705076754, 0.9999874655386736});
  r.K_rect = {199.6530123165822, 199.6530123165822, 177.43276376280926, 126.81215684365904};
  r.rect_size = {346, 260};
  r.baseline_m = 19.941771812941038 / 199.6530123165822;
  set_dsec_frame_cameras(&c);
  return c;
}

RigCalibration dsec_rig() {
  RigCalibration c;
  set_dsec_frame_cameras(&c);
  StereoRig& r = c.rig;
  r.left = CameraModel({640, 480}, {553.4686750102932, 553.3994078799127, 346.65339162053317, 216.52092103243012},
                       DistortionModel::RadTan,
                       {-0.09356476362537607, 0.19445779814646236, 7.642434980998821e-05, 0.0019563864604273664});
  r.right = CameraModel({640, 480}, {552.1819422959984, 551.4454720096484, 336.87432177064744, 226.32630571403274},
                        DistortionModel::RadTan,
                        {-0.09493681546997375, 0.2021148065491477, 0.0005821287651820125, 0.0014552921745527136});
  const SE3 T_32 =
      se3_from_rows({0.9999876185667624, -0.0034167786978265787, -0.0036177806040117192, -0.046041759529914676,
                     0.0033579259589126046, 0.9998639316478117, -0.016150619896091543, -0.0011068440180470077,
                     0.0036724714325840242, 0.01613827168886575, 0.9998630251891839, 0.012672727774474509});
  r.T_right_left = T_32 * c.T_21 * c.T_10;
  r.R_rect_left = so3_from_rows({0.9998660626332526, -0.0031936428516894507, 0.01605171142316844, 0.00322963955629375,
                                 0.9999923268645124, -0.002217124361550897, -0.016044507552843316,
                                 0.0022686686479106185, 0.999868704840767});
  r.R_rect_right = so3_from_rows({0.9999629516181691, 0.008180530705816464, -0.002678489957183349,
                                  -0.008174502295026588, 0.999964047986517, 0.0022539402493415546,
                                  0.0026968320874951037, -0.002231961422200389, 0.999993872703679});
  r.K_rect = {569.2873535700672, 569.2873535700672, 336.2678413391113, 222.2889060974121};
  r.rect_size = {640, 480};
  r.baseline_m = 1.0 / 1.6693566743882104;
  return c;
}

RigCalibration pinhole_rig(const RigOptions& o) {
  RigCalibration c;
  const SensorSize size{o.width_px, o.height_px};
  const PinholeIntrinsics K{o.focal_px, o.focal_px, 0.5 * (o.width_px - 1), 0.5 * (o.height_px - 1)};
  const CameraModel cam(size, K, DistortionModel::None, {0.0, 0.0, 0.0, 0.0});
  // Right camera at +baseline along x of the left frame: p_right = p_left - (b, 0, 0).
  const SE3 T_right_left(SO3(), Vec3(-o.baseline_m, 0.0, 0.0));
  c.rig = make_rectified_rig(cam, cam, T_right_left, K, size);
  // Made-up frame cameras: a pinhole pair 1.2 times the event focal length, frame-left 5 cm to the
  // right of the event-left camera, frame baseline = event baseline - 10 cm (at least 5 cm).
  const PinholeIntrinsics Kf{1.2 * o.focal_px, 1.2 * o.focal_px, 0.5 * (o.width_px - 1), 0.5 * (o.height_px - 1)};
  c.frame_left = CameraModel(size, Kf, DistortionModel::None, {0.0, 0.0, 0.0, 0.0});
  c.frame_right = c.frame_left;
  c.T_10 = SE3(SO3(), Vec3(-0.05, 0.0, 0.0));
  c.T_21 = SE3(SO3(), Vec3(-std::max(0.05, o.baseline_m - 0.1), 0.0, 0.0));
  const StereoRig frames = make_rectified_rig(c.frame_left, c.frame_right, c.T_21, Kf, size);
  c.R_rect1 = frames.R_rect_left;
  c.R_rect2 = frames.R_rect_right;
  c.K_rect_frames = Kf;
  c.frame_rect_size = size;
  return c;
}

// The MVSEC DAVIS pair with radtan lenses: the real intrinsics, radial coefficients least-squares fitted
// to each real equidistant lens over the sensor's field of view (distorted radius within ~7 px at the
// corners, monotonic well beyond them), small made-up tangential terms.
void use_mvsec_radtan_lenses(StereoRig* r) {
  r->left = CameraModel(r->left.size(), r->left.intrinsics(), DistortionModel::RadTan, {-0.2732, 0.0428, 2e-4, -3e-4});
  r->right =
      CameraModel(r->right.size(), r->right.intrinsics(), DistortionModel::RadTan, {-0.2741, 0.0431, -1e-4, 2e-4});
}

RigCalibration base_rig(const RigOptions& options) {
  switch (options.kind) {
    case RigKind::Mvsec:
      return mvsec_rig();
    case RigKind::Dsec:
      return dsec_rig();
    case RigKind::Pinhole:
      if (options.width_px < 8 || options.height_px < 8 || !(options.focal_px > 1.0) || !(options.baseline_m > 0.0)) {
        throw ConfigError("sim options",
                          {{"/rig", "pinhole rig needs width/height >= 8, focal_px > 1, baseline_m > 0"}});
      }
      return pinhole_rig(options);
  }
  return mvsec_rig();
}

}  // namespace

RigCalibration make_rig(const RigOptions& options) {
  if (options.kind == RigKind::Pinhole && options.lens != RigLens::Dataset) {
    throw ConfigError("sim options", {{"/rig/lens", "the pinhole rig has no lens model to choose (use \"dataset\")"}});
  }
  if (options.kind == RigKind::Dsec && options.lens == RigLens::Equidistant) {
    throw ConfigError("sim options", {{"/rig/lens", "= \"equidistant\": the DSEC layout stores radtan cameras only"}});
  }
  if (options.right_rotation_deg.size() != 3) {
    throw ConfigError("sim options", {{"/rig/right_rotation_deg", "expected three numbers (x, y, z degrees)"}});
  }
  RigCalibration c = base_rig(options);
  if (options.kind == RigKind::Mvsec && options.lens == RigLens::RadTan) use_mvsec_radtan_lenses(&c.rig);
  const Vec3 rot_deg(options.right_rotation_deg[0], options.right_rotation_deg[1], options.right_rotation_deg[2]);
  if (rot_deg != Vec3::Zero()) {
    // The right camera turns about its own centre: p_right' = R_extra p_right. The rectification of the
    // dataset no longer fits, so the pair is rectified anew with the dataset's K_rect and size.
    constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
    const SE3 T_right_left = SE3(SO3::exp(kDegToRad * rot_deg), Vec3::Zero()) * c.rig.T_right_left;
    c.rig = make_rectified_rig(c.rig.left, c.rig.right, T_right_left, c.rig.K_rect, c.rig.rect_size);
  }
  return c;
}

}  // namespace esvo::sim
