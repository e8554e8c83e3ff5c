# drcd's bearer tokens: the file DRCD_TOKENS names, mounted at
# /run/secrets/drcd/tokens. drcd refuses to listen on 0.0.0.0 without it.
#
# THIS IS A TEMPLATE. Its placeholder line is deliberately not a valid token
# (it has spaces): a drcd started with it exits at once with "tokens file
# /run/secrets/drcd/tokens line 3: a token may only contain ...", rather
# than accept a token that is written in a public repository. The validator
# (tests/deploy/) fails if a usable token is ever committed here.
#
# Replace it outside git, e.g. with an overlay whose kustomization.yaml has
#   resources: [../k8s]   # or a path/URL to this folder
#   secretGenerator:
#     - name: drcd-tokens
#       behavior: replace
#       files: [tokens]    # a local file, one token per line, not committed
#       options: {disableNameSuffixHash: true}
# or, without kustomize, after the first apply:
#   kubectl create secret generic drcd-tokens --from-file=tokens=./tokens \
#     --dry-run=client -o yaml | kubectl apply -f -
# (a later `kubectl apply -k deploy/k8s` would put the placeholder back).
# A token is made of A-Z a-z 0-9 - . _ ~ + / (and trailing =); make it long
# and random, e.g. `openssl rand -base64 32`. Clients send `Authorization:
# Bearer TOKEN`; each token sees only its own controllers and experiments.
apiVersion: v1
kind: Secret
metadata:
  name: drcd-tokens
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/part-of: drc
type: Opaque
stringData:
  tokens: |
    # drcd bearer tokens, one per line; lines starting with # are ignored.
    # Each line below is a token (A-Z a-z 0-9 - . _ ~ + / and trailing =).
    REPLACE ME with one bearer token per line
