#pragma once
// Chi-square statistics when the sigmas are themselves estimated from a few replicate runs.
// With sigma_i^2 estimated from nu_i effective degrees of freedom, (r_i / sigma_hat_i)^2 is
// larger on average than a chi^2_1 variable (E[1/s^2] > 1/E[s^2]) and has heavier tails (a
// normalised F(1, nu)); these functions give the corrections and the thresholds that follow.
namespace granary::analysis {

// Wilson-Hilferty: the quantile of chi^2(n) at the standard-normal quantile z (0 for n <= 0).
double chi_square_quantile(double n, double z);

// The quantile at z of a sum with mean n and variance `variance`, taken as a scaled chi^2
// a chi^2_b with a b = n and 2 a^2 b = variance (plain chi^2(n) when the variance is not > 0).
double scaled_chi_square_quantile(double n, double variance, double z);

// z^2, at most k^2 (k <= 0: z^2): one sample from a heavy tail cannot carry a verdict alone.
double robust_square(double z, double k);

// Effective degrees of freedom of a variance taken half from its own estimate (own dof) and
// half from a pooled one: 4 / (1/own + 1/pooled); either one alone when the other is not > 0.
double combined_dof(double own, double pooled);

// For a variance estimated with nu degrees of freedom (s_hat^2 ~ s^2 chi^2_nu / nu):
// E[s^2 / s_hat^2] = nu / (nu - 2), the factor that makes a squared z unbiased (nu >= 3 taken);
double spread_mean_inflation(double nu);
// the variance of a normalised F(1, nu) over 2 (the chi^2_1 variance): (nu - 1) / (nu - 4);
double spread_variance_factor(double nu);
// and the factor on the variance of a difference of two such terms: (nu - 2) / (nu - 4)
// (nu >= 5 taken for both). A non-finite nu is a known variance: factor 1.
double spread_difference_factor(double nu);

}  // namespace granary::analysis
