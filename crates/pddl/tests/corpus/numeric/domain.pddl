;; Fuelled transport: a numeric STRIPS domain. Driving burns fuel in proportion to the
;; road length; refuelling at a depot fills the tank; the metric counts fuel bought.
(define (domain fuel-transport)
  (:requirements :strips :typing :numeric-fluents :negative-preconditions)
  (:types vehicle place cargo - object
          depot - place)
  (:predicates (at ?v - vehicle ?p - place)
               (cargo-at ?c - cargo ?p - place)
               (loaded ?c - cargo ?v - vehicle)
               (road ?from ?to - place))
  (:functions (fuel ?v - vehicle)
              (capacity ?v - vehicle)
              (length ?from ?to - place)
              (burn-rate ?v - vehicle)
              (carried ?v - vehicle)
              (max-load ?v - vehicle)
              (fuel-bought) - number)
  (:action drive
    :parameters (?v - vehicle ?from ?to - place)
    :precondition (and (at ?v ?from) (road ?from ?to)
                       (>= (fuel ?v) (* (length ?from ?to) (burn-rate ?v))))
    :effect (and (not (at ?v ?from)) (at ?v ?to)
                 (decrease (fuel ?v) (* (length ?from ?to) (burn-rate ?v)))))
  (:action refuel
    :parameters (?v - vehicle ?d - depot)
    :precondition (and (at ?v ?d) (< (fuel ?v) (capacity ?v)))
    :effect (and (increase (fuel-bought) (- (capacity ?v) (fuel ?v)))
                 (assign (fuel ?v) (capacity ?v))))
  (:action load
    :parameters (?c - cargo ?v - vehicle ?p - place)
    :precondition (and (at ?v ?p) (cargo-at ?c ?p) (< (carried ?v) (max-load ?v)))
    :effect (and (not (cargo-at ?c ?p)) (loaded ?c ?v) (increase (carried ?v) 1)))
  (:action unload
    :parameters (?c - cargo ?v - vehicle ?p - place)
    :precondition (and (at ?v ?p) (loaded ?c ?v) (not (cargo-at ?c ?p)))
    :effect (and (cargo-at ?c ?p) (not (loaded ?c ?v)) (decrease (carried ?v) 1))))
