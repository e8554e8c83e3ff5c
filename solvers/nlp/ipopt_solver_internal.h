#pragma once

// Ipopt's headers stay in this file and ipopt_solver.cc: nothing else in drc
// sees them.

#include <chrono>
#include <string>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "solvers/nlp/ipopt_solver.h"

namespace drc {

/// Collects Ipopt's output in a string instead of stdout.
class StringJournal : public Ipopt::Journal {
 public:
  explicit StringJournal(Ipopt::EJournalLevel level) : Ipopt::Journal("drc-string", level) {}
  std::string text;

 protected:
  void PrintImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* str) override;
  void PrintfImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* format, va_list ap) override;
  void FlushBufferImpl() override {}
};

/// Adapts a NonlinearProgram to Ipopt's TNLP for one solve.
class ProgramAdapter : public Ipopt::TNLP {
 public:
  ProgramAdapter(const NonlinearProgram& program, const NlpWarmStart* warm_start,
                 std::chrono::steady_clock::time_point deadline, NlpSolution* solution);

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Index nele_jac,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index m,
              const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda, Ipopt::Number obj_value,
                         const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number d_norm,
                             Ipopt::Number regularization_size, Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

 private:
  const Eigen::Map<const Eigen::VectorXd> Point(const Ipopt::Number* x) const {
    return Eigen::Map<const Eigen::VectorXd>(x, program_.num_variables());
  }
  const NonlinearProgram& program_;
  const NlpWarmStart* warm_start_;
  std::chrono::steady_clock::time_point deadline_;
  NlpSolution* solution_;
  Eigen::VectorXd point_;  // reused copy of Ipopt's x
};

/// Owns the Ipopt application and the journal reused across solves.
class IpoptApplicationHolder {
 public:
  IpoptApplicationHolder();
  Ipopt::SmartPtr<Ipopt::IpoptApplication> application;
  Ipopt::SmartPtr<StringJournal> journal;
  bool initialized = false;
};

}  // namespace drc
