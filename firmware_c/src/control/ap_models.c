/* ap_models.c - f_q (5.4) and f_r (6.5): autopilot/controllers/models.py. */
#include "ap_models.h"

void ap_pitch_model_at(const ap_pitch_model_t *m, ap_scalar_t ratio, ap_pitch_model_t *out)
{
    const ap_scalar_t r2 = ap_mul(ratio, ratio);
    out->sin_theta = m->sin_theta;
    out->cos_theta = m->cos_theta;
    out->w = ap_mul(m->w, ratio);
    out->q = ap_mul(m->q, ratio);
    out->w_abs_w = m->w_abs_w;
    out->q_abs_q = m->q_abs_q;
    out->w2 = m->w2;
    out->q2 = m->q2;
    out->wq = m->wq;
    out->const_ = ap_mul(m->const_, r2);
    out->b_q = ap_mul(m->b_q, r2);
}

ap_scalar_t ap_f_q(const ap_pitch_model_t *m, ap_scalar_t theta, ap_scalar_t w, ap_scalar_t q)
{
    ap_scalar_t s = ap_mul(m->sin_theta, ap_sin(theta));
    s = ap_add(s, ap_mul(m->cos_theta, ap_cos(theta)));
    s = ap_add(s, ap_mul(m->w, w));
    s = ap_add(s, ap_mul(m->q, q));
    s = ap_add(s, ap_mul(ap_mul(m->w_abs_w, w), ap_abs(w)));
    s = ap_add(s, ap_mul(ap_mul(m->q_abs_q, q), ap_abs(q)));
    s = ap_add(s, ap_mul(ap_mul(m->w2, w), w));
    s = ap_add(s, ap_mul(ap_mul(m->q2, q), q));
    s = ap_add(s, ap_mul(ap_mul(m->wq, w), q));
    return ap_add(s, m->const_);
}

ap_scalar_t ap_f_r(const ap_lateral_model_t *m, ap_scalar_t v, ap_scalar_t r)
{
    ap_scalar_t s = ap_add(ap_mul(m->fr_v, v), ap_mul(m->fr_r, r));
    s = ap_add(s, ap_mul(ap_mul(m->fr_vv, v), ap_abs(v)));
    return ap_add(s, ap_mul(ap_mul(m->fr_rr, r), ap_abs(r)));
}
