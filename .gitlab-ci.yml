# Your fork's reports as a CI artifact (GitLab CI). Builds bauv, runs the tests and writes the
# report of every study file under studies/ into reports/ with .ci/reports, the script that
# .ci/run also runs, and keeps reports/ as the job's artifact (the pipeline's page, Job
# artifacts). Publishing to GitLab Pages is optional: set the CI/CD variable PUBLISH_REPORTS
# to "true" (Settings, CI/CD, Variables); pipelines of the default branch then run the job
# "pages", which publishes the reports with an index page (.ci/site).
stages:
  - reports
  - deploy

reports:
  stage: reports
  image: rust:1-bookworm
  timeout: 2h
  variables:
    CARGO_HOME: $CI_PROJECT_DIR/.cargo-home
  cache:
    key:
      files:
        - Cargo.lock
    paths:
      - .cargo-home/registry/
      - target/
  script:
    - bash .ci/reports
  artifacts:
    name: reports
    paths:
      - reports/
    expire_in: 30 days

pages:
  stage: deploy
  image: debian:bookworm-slim
  needs:
    - job: reports
      artifacts: true
  script:
    - bash .ci/site public
  artifacts:
    paths:
      - public
  rules:
    - if: $CI_COMMIT_BRANCH == $CI_DEFAULT_BRANCH && $PUBLISH_REPORTS == "true"
