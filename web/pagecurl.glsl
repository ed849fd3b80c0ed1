// The pagecurl shader library in GLSL ES 3.00 (no #version line and no main: include it above your own main), made by pagecurl 0.1.0 with
//   pagecurl shader --lang glsl --orientation flat --direction ltr --thickness 0.1mm
// Each function takes a page point page_xy in metres (page frame: x away from the binding,
// y along it) and curl = (theta, apex_y, rotation) in radians and metres, and returns glTF
// coordinates of the page as a pagecurl export with these options holds it:
//   pagecurl_position(page_xy, curl), pagecurl_normal(page_xy, curl): the front face;
//   pagecurl_back_position(page_xy, curl), pagecurl_back_normal(page_xy, curl): the back face;
//   pagecurl_rim_normal(a_xy, b_xy, curl): the rim's outward normal along a boundary segment.
// theta >= pi/2 is a flat page. The curl's rules (apex below the page, no scroll, nothing
// below the book) are the caller's to keep: pagecurl's turns and drag solver keep them.

struct PagecurlSurface {
    vec3 position;
    vec3 normal;
};
const float PAGECURL_HALF_THICKNESS = 5e-5;
const float PAGECURL_MIRROR_X = 1.0;
const bool PAGECURL_UPRIGHT = false;
const float PAGECURL_FLAT_THETA = 1.5707964;
const float PAGECURL_FAR_APEX = -3e38;
const float PAGECURL_TAN_EIGHTH_PI = 0.41421357;
const float PAGECURL_QUARTER_PI = 0.7853982;
const float PAGECURL_HALF_PI = 1.5707964;
const float PAGECURL_PI = 3.1415927;
const float PAGECURL_TWO_OVER_PI = 0.63661975;
const float PAGECURL_PIO2_A = 1.5703125;
const float PAGECURL_PIO2_B = 0.0004838705;
const float PAGECURL_PIO2_C = -4.371139e-8;


float pagecurl_atan_poly(float zz) {
    return ((((((0.08520492 * zz) - 0.14024143) * zz) + 0.19991238) * zz) - 0.33333287);
}

float pagecurl_sin_poly(float rr) {
    return ((((-0.0001958789 * rr) + 0.008332748) * rr) - 0.16666664);
}

float pagecurl_cos_poly(float rr_1) {
    return ((((2.4547942e-5 * rr_1) - 0.0013888302) * rr_1) + 0.041666664);
}

float pagecurl_atan(float y, float x) {
    float r = 0.0;
    float ax = abs(x);
    float ay = abs(y);
    float hi = ((ax > ay) ? ax : ay);
    float lo = ((ax > ay) ? ay : ax);
    bool about_quarter = (lo > (PAGECURL_TAN_EIGHTH_PI * hi));
    float num = (about_quarter ? (lo - hi) : lo);
    float den = (about_quarter ? (lo + hi) : hi);
    float z = (num / ((den > 0.0) ? den : 1.0));
    float zz_1 = (z * z);
    float _e22 = pagecurl_atan_poly(zz_1);
    r = (z + ((z * zz_1) * _e22));
    float _e26 = r;
    float _e27 = r;
    r = (about_quarter ? (_e27 + PAGECURL_QUARTER_PI) : _e26);
    float _e31 = r;
    float _e33 = r;
    r = ((ay > ax) ? (PAGECURL_HALF_PI - _e33) : _e31);
    float _e37 = r;
    float _e39 = r;
    r = ((x < 0.0) ? (PAGECURL_PI - _e39) : _e37);
    float _e44 = r;
    float _e45 = r;
    return ((y < 0.0) ? -(_e45) : _e44);
}

vec2 pagecurl_sin_cos(float v) {
    float n = roundEven((v * PAGECURL_TWO_OVER_PI));
    int q = (int(n) & 3);
    float r_1 = (((v - (n * PAGECURL_PIO2_A)) - (n * PAGECURL_PIO2_B)) - (n * PAGECURL_PIO2_C));
    float rr_2 = (r_1 * r_1);
    float _e18 = pagecurl_sin_poly(rr_2);
    float s = (r_1 + ((r_1 * rr_2) * _e18));
    float _e26 = pagecurl_cos_poly(rr_2);
    float c = ((1.0 - (0.5 * rr_2)) + ((rr_2 * rr_2) * _e26));
    bool odd = ((q & 1) == 1);
    float a = (odd ? c : s);
    float b = (odd ? s : c);
    return vec2((((q & 2) == 2) ? -(a) : a), ((((q + 1) & 2) == 2) ? -(b) : b));
}

PagecurlSurface pagecurl_surface(vec2 page_xy, vec3 curl) {
    vec3 position = vec3(0.0);
    vec3 normal = vec3(0.0, 0.0, 1.0);
    bool local = false;
    position = vec3(page_xy, 0.0);
    if ((curl.x < PAGECURL_FLAT_THETA)) {
        local = (curl.y > PAGECURL_FAR_APEX);
    } else {
        local = false;
    }
    bool _e19 = local;
    if (_e19) {
        vec2 _e21 = pagecurl_sin_cos(curl.x);
        float sin_t = _e21.x;
        float cos_t = _e21.y;
        float dy = (page_xy.y - curl.y);
        float r_apex = sqrt(((page_xy.x * page_xy.x) + (dy * dy)));
        float _e34 = pagecurl_atan(page_xy.x, dy);
        vec2 _e38 = pagecurl_sin_cos((_e34 * (0.5 / sin_t)));
        float s_1 = _e38.x;
        float c_1 = _e38.y;
        float sin_beta = ((2.0 * s_1) * c_1);
        float one_minus_cos_beta = ((2.0 * s_1) * s_1);
        float denominator = (r_apex * (r_apex + dy));
        float one_minus_cos_alpha = ((denominator > 0.0) ? ((page_xy.x * page_xy.x) / denominator) : 2.0);
        position = vec3(((r_apex * sin_t) * sin_beta), (page_xy.y + (r_apex * (one_minus_cos_alpha - ((sin_t * sin_t) * one_minus_cos_beta)))), (((r_apex * sin_t) * cos_t) * one_minus_cos_beta));
        normal = vec3((-(cos_t) * sin_beta), ((sin_t * cos_t) * one_minus_cos_beta), (1.0 - ((cos_t * cos_t) * one_minus_cos_beta)));
    }
    vec2 _e79 = pagecurl_sin_cos(curl.z);
    float sin_r = _e79.x;
    float cos_r = _e79.y;
    float _e83 = position.x;
    float _e86 = position.z;
    float _e90 = position.y;
    float _e92 = position.x;
    float _e95 = position.z;
    float _e100 = normal.x;
    float _e103 = normal.z;
    float _e107 = normal.y;
    float _e109 = normal.x;
    float _e112 = normal.z;
    return PagecurlSurface(vec3(((_e83 * cos_r) - (_e86 * sin_r)), _e90, ((_e92 * sin_r) + (_e95 * cos_r))), vec3(((_e100 * cos_r) - (_e103 * sin_r)), _e107, ((_e109 * sin_r) + (_e112 * cos_r))));
}

vec3 pagecurl_face(PagecurlSurface surface, float side) {
    vec3 lifted = (surface.position + vec3(0.0, 0.0, 5e-5));
    return (lifted + (PAGECURL_HALF_THICKNESS * (side * surface.normal)));
}

vec3 pagecurl_place(vec3 v_1) {
    vec3 m = vec3((v_1.x * PAGECURL_MIRROR_X), v_1.y, v_1.z);
    if (PAGECURL_UPRIGHT) {
        return m;
    }
    return vec3(m.x, m.z, -(m.y));
}

vec3 pagecurl_position(vec2 page_xy_1, vec3 curl_1) {
    PagecurlSurface _e2 = pagecurl_surface(page_xy_1, curl_1);
    vec3 _e4 = pagecurl_face(_e2, 1.0);
    vec3 _e5 = pagecurl_place(_e4);
    return _e5;
}

vec3 pagecurl_normal(vec2 page_xy_2, vec3 curl_2) {
    PagecurlSurface _e2 = pagecurl_surface(page_xy_2, curl_2);
    vec3 _e4 = pagecurl_place(_e2.normal);
    return _e4;
}

vec3 pagecurl_back_position(vec2 page_xy_3, vec3 curl_3) {
    PagecurlSurface _e2 = pagecurl_surface(page_xy_3, curl_3);
    vec3 _e4 = pagecurl_face(_e2, -1.0);
    vec3 _e5 = pagecurl_place(_e4);
    return _e5;
}

vec3 pagecurl_back_normal(vec2 page_xy_4, vec3 curl_4) {
    PagecurlSurface _e2 = pagecurl_surface(page_xy_4, curl_4);
    vec3 _e5 = pagecurl_place(-(_e2.normal));
    return _e5;
}

vec3 pagecurl_rim_normal(vec2 a_xy, vec2 b_xy, vec3 curl_5) {
    bool local_1 = false;
    PagecurlSurface _e3 = pagecurl_surface(a_xy, curl_5);
    PagecurlSurface _e4 = pagecurl_surface(b_xy, curl_5);
    vec3 _e6 = pagecurl_face(_e4, 1.0);
    vec3 _e8 = pagecurl_face(_e3, 1.0);
    vec3 along = (_e6 - _e8);
    vec3 n_1 = cross(along, _e3.normal);
    float length_ = sqrt(dot(n_1, n_1));
    if ((length_ > 0.0)) {
        local_1 = true;
    } else {
        local_1 = false;
    }
    bool _e25 = local_1;
    vec3 outward = (_e25 ? (n_1 * (1.0 / length_)) : vec3(0.0));
    vec3 _e27 = pagecurl_place(outward);
    return _e27;
}
